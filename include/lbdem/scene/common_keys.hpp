// Declares [simulation], [output] and [geometry]: the tables every scene has.
#pragma once

namespace lbdem::scene {

class Schema;
void declare_common_keys(Schema& s);

}  // namespace lbdem::scene
