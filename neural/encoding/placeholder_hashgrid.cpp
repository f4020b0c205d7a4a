// TEMPORARY (branch `encodings`): the hash grid is written on another branch; this empty
// registration lets the registry link until it is merged. Deleted before the branch is done.
#include "neural/encoding/encoding.h"

namespace nrlab::neural {

void register_hashgrid_encoding(EncodingRegistry&) {}

}  // namespace nrlab::neural
