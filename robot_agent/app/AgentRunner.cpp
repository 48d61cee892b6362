#include "AgentRunner.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <stdexcept>
#include <string>

#include <poll.h>
#include <pthread.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

namespace punctual {

namespace {

// Only a socket that nobody listens on is removed: anything else at the path (a regular
// file, a directory, a live agent's socket) is refused, never replaced.
void remove_stale_socket(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw std::runtime_error("--socket: cannot inspect " + path + ": " + std::strerror(errno));
  }
  if (!S_ISSOCK(st.st_mode)) {
    throw std::runtime_error("--socket: " + path +
                             " exists and is not a socket; refusing to replace it");
  }
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof address.sun_path - 1);
  const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (probe < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const bool live =
      ::connect(probe, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  ::close(probe);
  if (live) {
    throw std::runtime_error("--socket: " + path +
                             " is in use by a listening process; refusing to replace it");
  }
  ::unlink(path.c_str());  // a stale socket of an earlier run
}

std::string error_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  void reset(int fd = -1) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_;
};

sigset_t stop_set() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

enum class Waited { Readable, Stop, Error };

// Waits until `fd` is readable or a stop signal is pending.
Waited wait_readable(int fd, int signal_fd) {
  for (;;) {
    pollfd fds[2] = {{fd, POLLIN, 0}, {signal_fd, POLLIN, 0}};
    const int n = ::poll(fds, 2, -1);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Waited::Error;
    }
    if ((fds[1].revents & POLLIN) != 0) return Waited::Stop;
    if (fds[0].revents != 0) return Waited::Readable;
  }
}

// Reads `fd` to its end, line by line. Returns false when a stop signal came first.
bool pump(int fd, int signal_fd, StreamAgent& stream) {
  LineSplitter splitter;
  auto apply = [&](const std::string& line) { stream.apply_line(line, stream.stats().lines + 1); };
  auto overlong = [&](std::size_t bytes) {
    stream.reject_line(stream.stats().lines + 1,
                       "longer than " + std::to_string(kMaxLineBytes) + " bytes (" +
                           std::to_string(bytes) + "); skipped");
  };
  char buffer[4096];
  for (;;) {
    const Waited w = wait_readable(fd, signal_fd);
    if (w == Waited::Stop) return false;
    if (w == Waited::Error) throw std::runtime_error(error_text("poll"));
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      throw std::runtime_error(error_text("read"));
    }
    if (n == 0) {
      splitter.finish(apply, overlong);
      return true;
    }
    splitter.feed(buffer, static_cast<std::size_t>(n), apply, overlong);
  }
}

}  // namespace

void LineSplitter::feed(const char* data, std::size_t size,
                        const std::function<void(const std::string&)>& on_line,
                        const std::function<void(std::size_t)>& on_overlong) {
  std::size_t at = 0;
  while (at < size) {
    // Only the new bytes are searched: a long line costs its length once, not per read.
    const void* found = std::memchr(data + at, '\n', size - at);
    const std::size_t end =
        found != nullptr ? static_cast<std::size_t>(static_cast<const char*>(found) - data) : size;
    const std::size_t piece = end - at;
    if (overlong_) {
      dropped_ += piece;
    } else if (pending_.size() + piece > max_) {
      overlong_ = true;
      dropped_ = pending_.size() + piece;
      std::string().swap(pending_);
    } else {
      pending_.append(data + at, piece);
    }
    if (found == nullptr) break;
    deliver(on_line, on_overlong);
    at = end + 1;
  }
}

void LineSplitter::deliver(const std::function<void(const std::string&)>& on_line,
                           const std::function<void(std::size_t)>& on_overlong) {
  if (overlong_) {
    if (on_overlong) on_overlong(dropped_);
    overlong_ = false;
    dropped_ = 0;
    return;
  }
  std::string line;
  line.swap(pending_);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  on_line(line);
}

void LineSplitter::finish(const std::function<void(const std::string&)>& on_line,
                          const std::function<void(std::size_t)>& on_overlong) {
  if (overlong_ || !pending_.empty()) deliver(on_line, on_overlong);
}

void block_stop_signals() {
  const sigset_t set = stop_set();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

InputEnd run_agent_input(const AgentInput& input, StreamAgent& stream) {
  block_stop_signals();
  const sigset_t set = stop_set();
  Fd signal_fd(::signalfd(-1, &set, SFD_CLOEXEC));
  if (signal_fd.get() < 0) throw std::runtime_error(error_text("signalfd"));

  if (input.socket_path.empty()) {
    return pump(STDIN_FILENO, signal_fd.get(), stream) ? InputEnd::EndOfInput
                                                        : InputEnd::StopSignal;
  }

  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (input.socket_path.size() >= sizeof address.sun_path) {
    throw std::runtime_error("--socket: path longer than " +
                             std::to_string(sizeof address.sun_path - 1) + " characters");
  }
  std::strncpy(address.sun_path, input.socket_path.c_str(), sizeof address.sun_path - 1);
  Fd listener(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (listener.get() < 0) throw std::runtime_error(error_text("socket"));
  remove_stale_socket(input.socket_path);
  if (::bind(listener.get(), reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    throw std::runtime_error(error_text(("bind " + input.socket_path).c_str()));
  }
  if (::listen(listener.get(), 4) != 0) throw std::runtime_error(error_text("listen"));

  // One robot stack at a time; a new connection continues the same task state.
  for (;;) {
    const Waited w = wait_readable(listener.get(), signal_fd.get());
    if (w == Waited::Stop) break;
    if (w == Waited::Error) throw std::runtime_error(error_text("poll"));
    Fd connection(::accept4(listener.get(), nullptr, nullptr, SOCK_CLOEXEC));
    if (connection.get() < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      throw std::runtime_error(error_text("accept"));
    }
    if (!pump(connection.get(), signal_fd.get(), stream)) break;
  }
  ::unlink(input.socket_path.c_str());
  return InputEnd::StopSignal;  // a socket is read until a stop signal
}

}  // namespace punctual
