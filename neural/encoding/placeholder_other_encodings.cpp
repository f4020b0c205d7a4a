// TEMPORARY (branch hashgrid only): the other encodings are written in another branch; these
// empty registrations let this branch link. Deleted before the branch is merged.
#include "neural/encoding/encoding.h"

namespace nrlab::neural {

void register_identity_encoding(EncodingRegistry&) {}
void register_frequency_encoding(EncodingRegistry&) {}
void register_spherical_harmonics_encoding(EncodingRegistry&) {}
void register_oneblob_encoding(EncodingRegistry&) {}
void register_triangle_wave_encoding(EncodingRegistry&) {}
void register_composite_encoding(EncodingRegistry&) {}

}  // namespace nrlab::neural
