#include "viz/display.h"

#include <X11/Xlib.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

#include "core/util/check.h"

namespace regnet {

namespace {

// The private X server started for this process, if any; killed at exit.
pid_t g_xvfb_pid = -1;
std::string g_xvfb_display;

void KillPrivateXvfb() {
  if (g_xvfb_pid <= 0) return;
  kill(g_xvfb_pid, SIGTERM);
  waitpid(g_xvfb_pid, nullptr, 0);
  g_xvfb_pid = -1;
}

// The Xvfb executable on PATH, or "" when there is none.
std::string FindXvfb() {
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= dirs.size()) {
    size_t end = dirs.find(':', start);
    if (end == std::string::npos) end = dirs.size();
    const std::string candidate =
        (end > start ? dirs.substr(start, end - start) : ".") + "/Xvfb";
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return "";
}

// Reads the display number Xvfb writes to the pipe once it accepts
// connections (-displayfd: the server picks a free number itself, so two
// processes starting at once never collide). "" when it exits first or
// stays silent for 10 s.
std::string ReadDisplayNumber(int fd) {
  std::string number;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < deadline) {
    char c;
    const ssize_t n = read(fd, &c, 1);
    if (n == 1) {
      if (c == '\n') return number;
      number.push_back(c);
      continue;
    }
    if (n == 0) return "";  // Xvfb exited
    if (errno != EAGAIN && errno != EINTR) return "";
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return "";
}

// Starts `Xvfb -displayfd` with TCP off and returns ":N", or "" when it
// cannot be started. The server gets SIGTERM when this process dies (also on
// a crash) and at exit.
std::string StartPrivateXvfb() {
  const std::string xvfb = FindXvfb();
  if (xvfb.empty()) return "";
  int fds[2];
  if (pipe(fds) != 0) return "";
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return "";
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);
    close(fds[0]);
    const int null = open("/dev/null", O_RDWR);
    if (null >= 0) {
      dup2(null, STDIN_FILENO);
      dup2(null, STDOUT_FILENO);
      dup2(null, STDERR_FILENO);
    }
    const std::string fd = std::to_string(fds[1]);
    execl(xvfb.c_str(), "Xvfb", "-displayfd", fd.c_str(), "-screen", "0",
          "1280x1024x24", "-nolisten", "tcp", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  fcntl(fds[0], F_SETFL, O_NONBLOCK);
  const std::string number = ReadDisplayNumber(fds[0]);
  close(fds[0]);
  g_xvfb_pid = pid;
  std::atexit(KillPrivateXvfb);
  if (number.empty()) {
    KillPrivateXvfb();
    return "";
  }
  g_xvfb_display = ":" + number;
  return g_xvfb_display;
}

// One X connection for the whole process, opened on first use and never closed.
// Every render window reuses it: opening a fresh connection per window made
// back-to-back renders fail now and then with "bad X server connection" when
// several processes share one Xvfb (the test suite under ctest -j). Without
// DISPLAY a private Xvfb is started and DISPLAY set to it, so that headless
// machines render the same files as desktops.
Display* OpenSharedDisplay() {
  static std::once_flag once;
  static Display* display = nullptr;
  std::call_once(once, [] {
    const char* name = std::getenv("DISPLAY");
    if (name != nullptr && name[0] != '\0') {
      display = XOpenDisplay(name);
      return;
    }
    const std::string started = StartPrivateXvfb();
    if (started.empty()) return;
    setenv("DISPLAY", started.c_str(), 1);
    display = XOpenDisplay(started.c_str());
  });
  return display;
}

}  // namespace

bool HasDisplay() { return OpenSharedDisplay() != nullptr; }

void* SharedDisplayHandle() { return OpenSharedDisplay(); }

std::string PrivateXvfbDisplay() {
  OpenSharedDisplay();
  return g_xvfb_display;
}

std::string NoDisplayReason() {
  if (HasDisplay()) return "";
  const char* name = std::getenv("DISPLAY");
  if (name != nullptr && name[0] != '\0')
    return "DISPLAY='" + std::string(name) + "' cannot be opened";
  return FindXvfb().empty() ? "no X display (DISPLAY is not set and Xvfb is "
                              "not installed: apt-get install xvfb)"
                            : "no X display (DISPLAY is not set and a "
                              "private Xvfb did not start)";
}

void RequireDisplay(const std::string& what) {
  if (HasDisplay()) return;
  REGNET_THROW() << what << " needs an X display (VTK renders through "
                 << "X11/GLX only), but " << NoDisplayReason()
                 << "; install xvfb or set DISPLAY to a running X server";
}

}  // namespace regnet
