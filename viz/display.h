#pragma once

#include <string>

namespace regnet {

// Debian's VTK renders through X11/GLX only: without a reachable X display,
// creating a render window aborts the process. Everything in viz that renders
// calls RequireDisplay first so the CLI fails with a message instead
// (docs/ARCHITECTURE.md, decisions).
//
// Headless by default: when DISPLAY is not set, the first call below starts a
// private `Xvfb -displayfd N -nolisten tcp` (the server picks a free display
// number and reports it once it accepts connections), sets DISPLAY for this
// process and kills the server at exit; the server also gets SIGTERM when the
// thread that started it dies, so a crash leaves no Xvfb behind. Only where
// Xvfb is not installed is there no display.

// True when an X connection can be opened: to $DISPLAY when it is set, else
// to a private Xvfb (checked once; the connection stays open, see
// SharedDisplayHandle).
bool HasDisplay();

// The process-wide X connection (an X11 Display*, as void* so no X type leaks),
// or nullptr without a display. Render windows are given it instead of opening
// their own.
void* SharedDisplayHandle();

// ":N" of the private Xvfb this process started, or "" when it renders on the
// DISPLAY it was given (or on none).
std::string PrivateXvfbDisplay();

// Why there is no display (e.g. "no X display (DISPLAY is not set and Xvfb is
// not installed: ...)"), or "" when there is one.
std::string NoDisplayReason();

// Throws regnet::Error naming `what` and NoDisplayReason() when HasDisplay()
// is false.
void RequireDisplay(const std::string& what);

}  // namespace regnet
