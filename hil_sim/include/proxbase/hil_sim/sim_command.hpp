// Fault-injection and control commands, one vocabulary for the command line (--inject) and the
// control socket. Parsing is pure and reports what is wrong with a rejected command.
//
//   command line (--inject)        control socket          effect
//   fault:N[:CODE]@T               fault N [CODE]          latch a drive fault (EMCY CODE, default 0x2310)
//   silent:N@T                     silent N                node N stops sending and receiving
//   resume:N@T                     resume N                node N is back on the bus (drop/delay cleared)
//   drop:N:P[@T]                   drop N P                each frame to/from N is lost with probability P
//   delay:N:MS[ms][@T]             delay N MS              frames to/from N are delayed by MS
//                                  pose                    one JSON line: base pose and drive states
//                                  quit                    stop the simulator
// T is sim time in seconds ("2.0s", "2", "1500ms"); without @T the command applies at start.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace proxbase::hil_sim {

enum class SimCommandKind : std::uint8_t { kFault, kSilent, kResume, kDrop, kDelay, kPose, kQuit };

struct SimCommand {
  SimCommandKind kind = SimCommandKind::kPose;
  std::uint8_t node = 0;
  std::uint16_t fault_code = 0x2310;
  double probability = 0.0;  // kDrop, 0..1
  double delay_s = 0.0;      // kDelay
  double at_s = 0.0;         // sim time the command takes effect (--inject only)
};

struct SimCommandParse {
  bool ok = false;
  SimCommand command;
  std::string error;
};

SimCommandParse parse_inject_spec(std::string_view spec);     // "fault:1@2.0s"
SimCommandParse parse_control_command(std::string_view line);  // "fault 1 0x2310"

}  // namespace proxbase::hil_sim
