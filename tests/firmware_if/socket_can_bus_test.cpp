// SocketCanBus::open reports clearly why it cannot open (no CAN in the kernel, missing interface).
#include <gtest/gtest.h>

#include <string>

#include "proxbase/firmware_if/socket_can_bus.hpp"

namespace proxbase::firmware_if {
namespace {

TEST(SocketCanBus, open_on_a_missing_interface_says_why) {
  SocketCanBus bus;
  SocketCanOptions o;
  o.interface = "pbnocan9";
  const std::string err = bus.open(o);
  ASSERT_FALSE(err.empty());
  EXPECT_FALSE(bus.is_open());
  EXPECT_NE(err.find("pbnocan9"), std::string::npos) << err;
  // Host kernels without CAN fail at socket(); kernels with CAN at the interface lookup.
  const bool no_can = err.find("no SocketCAN support") != std::string::npos &&
                      err.find("Address family not supported") != std::string::npos;
  const bool no_if = err.find("no such interface") != std::string::npos;
  EXPECT_TRUE(no_can || no_if) << err;
  EXPECT_EQ(bus.status().state, BusState::kDown);
  CanFrame out[1];
  EXPECT_LT(bus.receive(out), 0);
  EXPECT_FALSE(bus.send(make_frame(0x123, {1})));
}

TEST(SocketCanBus, invalid_interface_name_is_refused) {
  SocketCanBus bus;
  SocketCanOptions o;
  o.interface = "a-very-long-interface-name";
  EXPECT_NE(bus.open(o).find("invalid interface name"), std::string::npos);
}

}  // namespace
}  // namespace proxbase::firmware_if
