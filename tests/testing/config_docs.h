// configs/README.md as data: which keys it documents per schema, for the tests that compare
// Config's key log with the documentation (tests/core/config/test_config_docs.cpp, and
// tests/neural/test_neural_config_docs.cpp for the LibTorch components).
//
// In the README, a "## " heading containing "(schema `NAME`)" (or several names: "(schema
// `scene` and `render`)") starts the documentation of those schemas, including its "### "
// subsections; keys are the first backticked cell of table rows. A documented key ending in `*`
// matches every key that starts with it (e.g. `objects[].material.*` for inline materials).
#pragma once

#include <map>
#include <set>
#include <string>

namespace nrlab::testing {

/// Documented keys of configs/README.md, per schema.
std::map<std::string, std::set<std::string>> documented_config_keys();

/// Whether `key` (a path of the key log, "a.b", "list[].c") is documented by `docs`: listed,
/// a section whose keys are listed, or matched by a `prefix*` entry.
bool is_documented_key(const std::set<std::string>& docs, const std::string& key);

/// ADD_FAILUREs for every key read so far (Config's key log) of the given schemas that the
/// README does not document; returns how many.
int report_undocumented_keys(const std::set<std::string>& schemas);

}  // namespace nrlab::testing
