#pragma once
// Python stages in the tofsim command: [[pipeline]] python = "module:function" starts an
// embedded interpreter (Debian's libpython, with its numpy) on first use.

namespace tof {

// Installs the loader (python_stages.h); nothing starts until a scene names a function.
void enable_embedded_python_stages();

}  // namespace tof
