// The source revision of the build (core/build_id.hpp).
#include "lbdem/core/build_id.hpp"

#include "lbdem_build_id.h"

namespace lbdem {

const char* build_id() {
  return LBDEM_BUILD_ID;
}

}  // namespace lbdem
