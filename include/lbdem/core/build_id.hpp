#pragma once
// The source revision this binary was built from, so that a run folder names the code that made
// it: `git describe --always --dirty --abbrev=12` of the checkout at build time ("-dirty" when
// tracked files differed from that commit), "unknown" when built outside a git checkout.
// Written by cmake/build_id.cmake at every build; only a changed revision recompiles.

namespace lbdem {

const char* build_id();

}  // namespace lbdem
