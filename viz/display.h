#pragma once

#include <string>

namespace regnet {

// Debian's VTK renders through X11/GLX only: without a reachable X display,
// creating a render window aborts the process. Everything in viz that renders
// calls RequireDisplay first so the CLI fails with a message instead
// (docs/ARCHITECTURE.md, decisions).

// True when $DISPLAY is set and an X connection to it can be opened (checked
// once; the connection stays open, see SharedDisplayHandle).
bool HasDisplay();

// The process-wide X connection (an X11 Display*, as void* so no X type leaks),
// or nullptr without a display. Render windows are given it instead of opening
// their own.
void* SharedDisplayHandle();

// Throws regnet::Error naming `what` and how to get a display (xvfb-run) when
// HasDisplay() is false.
void RequireDisplay(const std::string& what);

}  // namespace regnet
