<?xml version="1.0" encoding="UTF-8" ?>
<!-- proxbase on the robot: Cyclone DDS on the robot's home-network interface, so a tablet, a
     tracker or an operator's laptop on that network can join (with DDS Security: only holders of
     the robot's PKI credentials, see /etc/proxbase/pki).
     The interface is PROXBASE_DDS_INTERFACE from /etc/default/proxbase (the services read it),
     wlan0 when unset: set it there to the robot's interface (`ip -br link`), e.g. eth0 or wlp2s0.
     Never loopback here: that is the test configuration (config/dds/cyclonedds_loopback.xml).
     Discovery is multicast SPDP on that interface; add <Peers> below if the home network drops
     multicast (some Wi-Fi access points do). -->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${PROXBASE_DDS_INTERFACE:-wlan0}" />
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <!-- A participant that vanishes (a tablet out of range) is unmatched after this long; the
           stop topic's own 0.5 s liveliness lease is what the daemon's dead-man watches. -->
      <LeaseDuration>5s</LeaseDuration>
    </Discovery>
  </Domain>
</CycloneDDS>
