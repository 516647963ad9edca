#include "viz/display.h"

#include <X11/Xlib.h>

#include <cstdlib>
#include <mutex>

#include "core/util/check.h"

namespace regnet {

namespace {

// One X connection for the whole process, opened on first use and never closed.
// Every render window reuses it: opening a fresh connection per window made
// back-to-back renders fail now and then with "bad X server connection" when
// several processes share one Xvfb (the test suite under ctest -j).
Display* OpenSharedDisplay() {
  static std::once_flag once;
  static Display* display = nullptr;
  std::call_once(once, [] {
    const char* name = std::getenv("DISPLAY");
    if (name == nullptr || name[0] == '\0') return;
    display = XOpenDisplay(name);
  });
  return display;
}

}  // namespace

bool HasDisplay() { return OpenSharedDisplay() != nullptr; }

void* SharedDisplayHandle() { return OpenSharedDisplay(); }

void RequireDisplay(const std::string& what) {
  if (HasDisplay()) return;
  const char* name = std::getenv("DISPLAY");
  REGNET_THROW()
      << what << " needs an X display (VTK renders through X11/GLX only), "
      << (name == nullptr || name[0] == '\0'
              ? std::string("but DISPLAY is not set")
              : "but DISPLAY='" + std::string(name) + "' cannot be opened")
      << "; run under xvfb-run -a -s \"-screen 0 1280x1024x24\" or start "
         "Xvfb :77 and set DISPLAY=:77";
}

}  // namespace regnet
