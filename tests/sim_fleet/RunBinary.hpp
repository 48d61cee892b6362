#pragma once
// Runs one of our executables as a user would, with a bound on its time: its exit code, its
// standard output and its standard error. Optionally with standard output on a terminal (a
// pseudo-terminal), to see what a person at a terminal sees.

#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

namespace punctual::sim::test {

/// What a run printed and how it ended.
struct RunResult {
  int exit_code = -1;         ///< -1: still running at the timeout (then killed)
  std::string out;            ///< standard output (the terminal's text with a pty)
  std::string err;            ///< standard error
  double first_err_s = -1.0;  ///< seconds until the first byte on standard error; -1: none
};

/// Runs argv[0] with `argv`; kills it after `timeout`. `on_terminal`: standard output is a
/// pseudo-terminal.
inline RunResult run_binary(const std::vector<std::string>& argv, std::chrono::milliseconds timeout,
                            bool on_terminal = false) {
  RunResult result;
  int out_pipe[2] = {-1, -1};
  int err_pipe[2] = {-1, -1};
  if (::pipe(err_pipe) != 0) return result;
  int out_fd = -1;
  pid_t pid = -1;
  if (on_terminal) {
    int master = -1;
    pid = ::forkpty(&master, nullptr, nullptr, nullptr);
    out_fd = master;
  } else {
    if (::pipe(out_pipe) != 0) return result;
    pid = ::fork();
    out_fd = out_pipe[0];
  }
  if (pid == 0) {
    if (!on_terminal) ::dup2(out_pipe[1], STDOUT_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    ::close(STDIN_FILENO);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  if (!on_terminal) ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  const auto start = std::chrono::steady_clock::now();
  const auto until = start + timeout;
  bool out_open = true;
  bool err_open = true;
  while ((out_open || err_open) && std::chrono::steady_clock::now() < until) {
    pollfd fds[2] = {{out_open ? out_fd : -1, POLLIN, 0}, {err_open ? err_pipe[0] : -1, POLLIN, 0}};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
    if (::poll(fds, 2, static_cast<int>(std::max<long long>(1, left.count()))) <= 0) continue;
    char buf[4096];
    if (out_open && (fds[0].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      const ssize_t n = ::read(out_fd, buf, sizeof buf);
      if (n > 0) result.out.append(buf, static_cast<std::size_t>(n));
      else out_open = false;  // EOF, or EIO from a pty whose child is gone
    }
    if (err_open && (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      const ssize_t n = ::read(err_pipe[0], buf, sizeof buf);
      if (n > 0) {
        if (result.first_err_s < 0.0) {
          result.first_err_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        result.err.append(buf, static_cast<std::size_t>(n));
      } else {
        err_open = false;
      }
    }
  }
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) == 0) {
    // Still running: give it until the timeout, then kill it.
    while (std::chrono::steady_clock::now() < until && ::waitpid(pid, &status, WNOHANG) == 0) ::usleep(10000);
    if (::waitpid(pid, &status, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      ::close(out_fd);
      ::close(err_pipe[0]);
      return result;  // exit_code -1
    }
  }
  ::close(out_fd);
  ::close(err_pipe[0]);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

}  // namespace punctual::sim::test
