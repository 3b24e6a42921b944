#pragma once
// The message of the exception of type E that f() throws; a test failure (and "") when it throws
// another exception or none.
#include <gtest/gtest.h>

#include <exception>
#include <string>
#include <typeinfo>

namespace shearcell::testing {

template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected " << typeid(E).name() << ", got " << typeid(e).name() << ": " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected " << typeid(E).name() << ", nothing was thrown";
  return {};
}

}  // namespace shearcell::testing
