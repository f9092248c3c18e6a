// Test support: checking the error messages a user would read.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "sph/config.hpp"

namespace sph::testing_support {

// Succeeds when `part` occurs in `text`; the failure shows the whole text.
inline ::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << part << "' is not in: " << text;
}

// The message of the ConfigError that `f` throws; fails the test if none.
template <class F>
std::string config_error_of(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError";
  return "";
}

}  // namespace sph::testing_support
