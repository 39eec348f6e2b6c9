#include "proxbase/firmware_if/socket_can_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace proxbase::firmware_if {

const char* to_string(BusState s) noexcept {
  switch (s) {
    case BusState::kOk: return "ok";
    case BusState::kErrorWarning: return "error-warning";
    case BusState::kErrorPassive: return "error-passive";
    case BusState::kBusOff: return "bus-off";
    case BusState::kDown: return "down";
  }
  return "?";
}

namespace {

std::string errno_text(int e) { return std::string(std::strerror(e)) + " (errno " + std::to_string(e) + ")"; }

void to_linux(const CanFrame& in, can_frame& out) noexcept {
  std::memset(&out, 0, sizeof out);
  out.can_id = in.id & (in.is_extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (in.is_extended) out.can_id |= CAN_EFF_FLAG;
  if (in.is_rtr) out.can_id |= CAN_RTR_FLAG;
  out.len = in.dlc > 8 ? 8 : in.dlc;
  if (!in.is_rtr) std::memcpy(out.data, in.data.data(), out.len);
}

void from_linux(const can_frame& in, CanFrame& out) noexcept {
  out = CanFrame{};
  out.is_error_frame = (in.can_id & CAN_ERR_FLAG) != 0;
  out.is_extended = !out.is_error_frame && (in.can_id & CAN_EFF_FLAG) != 0;
  out.is_rtr = (in.can_id & CAN_RTR_FLAG) != 0;
  if (out.is_error_frame) {
    out.id = in.can_id & CAN_ERR_MASK;
  } else {
    out.id = in.can_id & (out.is_extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  }
  out.dlc = in.len > 8 ? 8 : in.len;
  if (!out.is_rtr) std::memcpy(out.data.data(), in.data, out.dlc);
}

}  // namespace

SocketCanBus::~SocketCanBus() { close(); }

void SocketCanBus::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  status_.state = BusState::kDown;
}

std::string SocketCanBus::open(const SocketCanOptions& o) {
  close();
  const std::string where = "CAN interface '" + o.interface + "': ";
  if (o.interface.empty() || o.interface.size() >= IFNAMSIZ) return where + "invalid interface name";
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    status_.last_errno = e;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      return where + "socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + errno_text(e) +
             ": this kernel has no SocketCAN support (modules can/can-raw not available); run "
             "under scripts/with_vcan.sh (User-Mode Linux) or on a kernel with CAN";
    }
    return where + "socket(PF_CAN) failed: " + errno_text(e);
  }
  auto fail = [&](const std::string& msg) {
    ::close(fd);
    return where + msg;
  };
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, o.interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    status_.last_errno = errno;
    return fail("no such interface (" + errno_text(errno) + "); create it, e.g. `ip link add dev " +
                o.interface + " type vcan && ip link set up " + o.interface + "`");
  }
  const int ifindex = ifr.ifr_ifindex;
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP) == 0) {
    return fail("interface is down; bring it up with `ip link set up " + o.interface + "`");
  }
  std::vector<can_filter> filters;
  for (const CanIdFilter& f : o.filters) filters.push_back({f.id, f.mask});
  // An empty filter list in SocketCAN means "receive nothing"; ours means "everything".
  if (!filters.empty() && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                                       static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
    return fail("setsockopt(CAN_RAW_FILTER) failed: " + errno_text(errno));
  }
  const can_err_mask_t err_mask =
      o.receive_error_frames ? (CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_CRTL | CAN_ERR_PROT |
                                CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR |
                                CAN_ERR_RESTARTED)
                             : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    return fail("setsockopt(CAN_RAW_ERR_FILTER) failed: " + errno_text(errno));
  }
  const int own = o.receive_own_frames ? 1 : 0;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0) {
    return fail("setsockopt(CAN_RAW_RECV_OWN_MSGS) failed: " + errno_text(errno));
  }
  const int one = 1;
  if (o.kernel_timestamps && ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) < 0) {
    return fail("setsockopt(SO_TIMESTAMPNS) failed: " + errno_text(errno));
  }
  ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);  // drop counter; optional
  if (o.receive_buffer_bytes > 0) {
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &o.receive_buffer_bytes, sizeof o.receive_buffer_bytes);
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    status_.last_errno = errno;
    return fail("bind failed: " + errno_text(errno));
  }
  fd_ = fd;
  status_ = BusStatus{};
  status_.state = BusState::kOk;
  return {};
}

bool SocketCanBus::send(const CanFrame& frame) noexcept {
  if (fd_ < 0) {
    ++status_.tx_dropped;
    return false;
  }
  can_frame raw;
  to_linux(frame, raw);
  const ssize_t n = ::send(fd_, &raw, sizeof raw, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof raw)) return true;
  status_.last_errno = n < 0 ? errno : EIO;
  if (status_.last_errno == ENETDOWN) status_.state = BusState::kDown;
  ++status_.tx_dropped;
  return false;
}

int SocketCanBus::receive(std::span<CanFrame> out) noexcept {
  if (fd_ < 0) return -EBADF;
  int count = 0;
  while (static_cast<std::size_t>(count) < out.size()) {
    can_frame raw;
    iovec iov{&raw, sizeof raw};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
      status_.last_errno = errno;
      if (errno == ENETDOWN) status_.state = BusState::kDown;
      return count > 0 ? count : -errno;
    }
    if (n < static_cast<ssize_t>(sizeof raw)) continue;  // CAN FD or truncated: not ours
    CanFrame& f = out[static_cast<std::size_t>(count)];
    from_linux(raw, f);
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts;
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        f.timestamp_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        status_.rx_dropped += dropped - last_overflow_count_;
        last_overflow_count_ = dropped;
      }
    }
    if (f.is_error_frame) account_error_frame(f);
    ++count;
  }
  return count;
}

void SocketCanBus::account_error_frame(const CanFrame& f) noexcept {
  ++status_.error_frames;
  if ((f.id & CAN_ERR_BUSOFF) != 0) {
    ++status_.bus_off_events;
    status_.state = BusState::kBusOff;
  }
  if ((f.id & CAN_ERR_RESTARTED) != 0) status_.state = BusState::kOk;
  if ((f.id & CAN_ERR_PROT) != 0) ++status_.protocol_violations;
  if ((f.id & CAN_ERR_ACK) != 0) ++status_.no_ack_errors;
  if ((f.id & CAN_ERR_CRTL) != 0) {
    ++status_.controller_problems;
    const std::uint8_t c = f.data[1];
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      status_.state = BusState::kErrorPassive;
    } else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      status_.state = BusState::kErrorWarning;
    } else if ((c & CAN_ERR_CRTL_ACTIVE) != 0) {
      status_.state = BusState::kOk;
    }
  }
}

bool SocketCanBus::wait_readable(std::chrono::nanoseconds timeout) noexcept {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(timeout).count();
  const int r = ::poll(&p, 1, static_cast<int>(ms < 0 ? 0 : ms));
  return r > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace proxbase::firmware_if
