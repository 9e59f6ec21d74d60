#pragma once
// Several conditions checked as one assertion. A helper that checks many things of one result
// collects them here and returns result(), and the test asserts it in its own body:
//   EXPECT_TRUE(recoveredWithin(r, 0.4));
// so that every test states its assertion where it is written, and a failure still lists each
// condition that failed (not just the first).

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace supervins::test {

class CheckList {
 public:
  /// Records `what` as a failure unless `ok`.
  void expect(bool ok, const std::string& what) {
    if (!ok) failures_.push_back(what);
  }
  /// a < b, or a failure "what: a is not below b".
  void expectLess(double a, double b, const std::string& what) {
    std::ostringstream text;
    text << what << ": " << a << " is not below " << b;
    expect(a < b, text.str());
  }

  /// |a - b| <= tolerance, or a failure "what: a is not within tolerance of b".
  void expectNear(double a, double b, double tolerance, const std::string& what) {
    std::ostringstream text;
    text.precision(10);
    text << what << ": " << a << " is not within " << tolerance << " of " << b;
    expect(std::abs(a - b) <= tolerance, text.str());
  }

  ::testing::AssertionResult result() const {
    if (failures_.empty()) return ::testing::AssertionSuccess();
    ::testing::AssertionResult r = ::testing::AssertionFailure();
    for (const std::string& f : failures_) r << "\n  " << f;
    return r;
  }

 private:
  std::vector<std::string> failures_;
};

}  // namespace supervins::test
