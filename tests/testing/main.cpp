// The main() of every test executable: fills the shared registries with the components of the
// libraries the test links (NRLAB_TEST_REGISTER names that library's register function, e.g.
// nrlab::register_core for tests/core/, nrlab::register_all for tests/scripts/), then runs
// GoogleTest. Registration is the application's explicit step (core/register.h); a family
// nobody filled fails loudly instead of giving tests an empty list to pass over.
#include <gtest/gtest.h>

#include NRLAB_TEST_REGISTER_HEADER

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  NRLAB_TEST_REGISTER();
  return RUN_ALL_TESTS();
}
