// The message of the exception of type E that `f` throws; a test failure (and "") when it
// throws nothing or another type. Tests compare messages: errors must name file, key, expected.
#ifndef IMOS_TESTS_SUPPORT_ERROR_OF_H_
#define IMOS_TESTS_SUPPORT_ERROR_OF_H_

#include <gtest/gtest.h>

#include <exception>
#include <functional>
#include <string>

namespace imos::testing_support {

template <class E>
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "unexpected exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "nothing was thrown";
  return "";
}

}  // namespace imos::testing_support

#endif  // IMOS_TESTS_SUPPORT_ERROR_OF_H_
