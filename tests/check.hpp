// A small assertion helper for plain test executables (no framework).
//   CHECK(cond)                     — condition holds
//   CHECK_NEAR(a, b, rtol, atol)    — |a - b| <= atol + rtol * |b|
//   CHECK_THROWS(expr, Exception)   — expr throws that exception type
//   CHECK_THROWS_WITH(expr, text)   — expr throws std::exception whose what() contains text
// Each failure prints file, line, the expression and the values, and is counted;
// a test's main ends with `return flextune_test::report();` so the exit code decides.
#pragma once

#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

namespace flextune_test {

inline int& failures() {
  static int count = 0;
  return count;
}
inline int& checks() {
  static int count = 0;
  return count;
}

inline void record(bool ok, const char* file, int line, const std::string& what) {
  ++checks();
  if (!ok) {
    ++failures();
    std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", file, line, what.c_str());
  }
}

inline bool near(double a, double b, double rtol, double atol) {
  if (std::isnan(a) || std::isnan(b)) return false;
  if (a == b) return true;  // also equal infinities
  return std::fabs(a - b) <= atol + rtol * std::fabs(b);
}

inline std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

inline int report() {
  std::fprintf(stderr, "%d checks, %d failed\n", checks(), failures());
  return failures() == 0 ? 0 : 1;
}

}  // namespace flextune_test

#define CHECK(cond) ::flextune_test::record(static_cast<bool>(cond), __FILE__, __LINE__, #cond)

#define CHECK_NEAR(a, b, rtol, atol)                                                   \
  do {                                                                                 \
    const double check_a_ = (a), check_b_ = (b);                                       \
    ::flextune_test::record(                                                           \
        ::flextune_test::near(check_a_, check_b_, (rtol), (atol)), __FILE__, __LINE__, \
        std::string(#a " ~ " #b ": ") + ::flextune_test::fmt(check_a_) + " vs " +      \
            ::flextune_test::fmt(check_b_) + " (rtol " #rtol ", atol " #atol ")");     \
  } while (0)

#define CHECK_THROWS(expr, Exception)                                                        \
  do {                                                                                       \
    bool check_thrown_ = false;                                                              \
    try {                                                                                    \
      (void)(expr);                                                                          \
    } catch (const Exception&) {                                                             \
      check_thrown_ = true;                                                                  \
    } catch (...) {                                                                          \
    }                                                                                        \
    ::flextune_test::record(check_thrown_, __FILE__, __LINE__, #expr " throws " #Exception); \
  } while (0)

#define CHECK_THROWS_WITH(expr, text)                                                  \
  do {                                                                                 \
    std::string check_msg_ = "<no exception>";                                         \
    try {                                                                              \
      (void)(expr);                                                                    \
    } catch (const std::exception& check_e_) {                                         \
      check_msg_ = check_e_.what();                                                    \
    }                                                                                  \
    ::flextune_test::record(                                                           \
        check_msg_.find(text) != std::string::npos, __FILE__, __LINE__,                \
        std::string(#expr " throws with '") + (text) + "', got '" + check_msg_ + "'"); \
  } while (0)
