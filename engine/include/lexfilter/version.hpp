#pragma once

namespace lexfilter {
// the engine's version, equal to lexfilter.__version__ (checked by a test)
const char* engine_version();
}  // namespace lexfilter
