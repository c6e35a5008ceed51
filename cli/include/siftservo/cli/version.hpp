// The tool's version (the CMake project version) and the git revision it was built from
// (`git describe --always --dirty`, "unknown" outside a git checkout), for --version, the
// summaries and the models' provenance.
#pragma once

namespace siftservo {
[[nodiscard]] const char* tool_version();
[[nodiscard]] const char* git_revision();
}  // namespace siftservo
