#include "lexfilter/version.hpp"

#ifndef LEXFILTER_VERSION
#error "LEXFILTER_VERSION must be defined by the build (from lexfilter/__init__.py)"
#endif

namespace lexfilter {
const char* engine_version() { return LEXFILTER_VERSION; }
}  // namespace lexfilter
