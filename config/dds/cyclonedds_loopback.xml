<?xml version="1.0" encoding="UTF-8" ?>
<!-- proxbase: Cyclone DDS on loopback only, unicast discovery (no multicast), short participant
     lease. Works on the host and inside User-Mode Linux (scripts/with_vcan.sh), where loopback
     is the only interface and multicast is unavailable. Select it with
       CYCLONEDDS_URI=file://<repo>/config/dds/cyclonedds_loopback.xml
     (config/dds/cyclonedds_env.sh or proxbase::comms::use_default_config_if_unset() do that).
     Domain id="any": the domain id comes from the application (tests pick random ones). -->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Unicast discovery scans this many participant indices on each peer: the most
           participants one test or the robot runs on one domain at once. -->
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1" />
      </Peers>
      <!-- A killed process stays matched for this long (Cyclone's default is 10 s); the stop
           topic's manual-by-topic lease (qos::stop, 0.5 s) is what the dead-man watches, so this
           lease is not a safety figure. Not shorter: a User-Mode Linux guest stalls every process
           for up to a second now and then, and with 1 s a stall let leases lapse; the secure
           handshake Cyclone then starts anew can hang until its 100 s timeout and leave the two
           participants unmatched for good (the companion on the vcan rig never reached the
           daemon, 4 runs of 4; with 5 s, 2 of 2 completed). The robot's file uses 5 s too. -->
      <LeaseDuration>5s</LeaseDuration>
    </Discovery>
  </Domain>
</CycloneDDS>
