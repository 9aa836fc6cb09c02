#pragma once
// fwtest: the firmware's tiny test framework. The same test sources build two ways:
//   - host (GRANULAR_FWTEST_GTEST defined): the macros are GoogleTest's, label `unit`;
//   - target (Cortex-M4F under QEMU): a static list of tests run by fwtest_main.cpp, output
//     through semihosting, exit code = number of failed tests (label `firmware-target`).
// No heap, no exceptions. Macros: FW_TEST, FW_EXPECT_{TRUE,FALSE,EQ,NE,LT,LE,GT,GE,NEAR},
// FW_ASSERT_TRUE (returns from the test on failure).
#if defined(GRANULAR_FWTEST_GTEST)
#include <gtest/gtest.h>
#define FW_TEST(suite, name) TEST(suite, name)
#define FW_EXPECT_TRUE(c) EXPECT_TRUE(c)
#define FW_EXPECT_FALSE(c) EXPECT_FALSE(c)
#define FW_EXPECT_EQ(a, b) EXPECT_EQ(a, b)
#define FW_EXPECT_NE(a, b) EXPECT_NE(a, b)
#define FW_EXPECT_LT(a, b) EXPECT_LT(a, b)
#define FW_EXPECT_LE(a, b) EXPECT_LE(a, b)
#define FW_EXPECT_GT(a, b) EXPECT_GT(a, b)
#define FW_EXPECT_GE(a, b) EXPECT_GE(a, b)
#define FW_EXPECT_NEAR(a, b, tol) EXPECT_NEAR(a, b, tol)
#define FW_ASSERT_TRUE(c) ASSERT_TRUE(c)
#else
#include <type_traits>

namespace fwtest {

struct TestCase {
  const char* suite;
  const char* name;
  void (*function)();
  TestCase* next;
};

/// Adds a test to the static list (called by FW_TEST's static initialiser).
bool register_test(TestCase* test);
/// Records a failure of the running test and prints where and what.
void fail(const char* file, int line, const char* expression, double a, double b);
/// Runs every registered test; returns the number of failed tests.
int run_all();

template <typename T>
double as_double(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return static_cast<double>(static_cast<std::underlying_type_t<T> >(v));
  } else if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(v);
  } else {
    return 0.0;
  }
}

}  // namespace fwtest

#define FWTEST_CAT2(a, b) a##b
#define FWTEST_CAT(a, b) FWTEST_CAT2(a, b)
#define FW_TEST(suite, name)                                                                      \
  static void fwtest_##suite##_##name();                                                          \
  static ::fwtest::TestCase fwtest_case_##suite##_##name{#suite, #name, &fwtest_##suite##_##name, \
                                                         nullptr};                                \
  [[maybe_unused]] static const bool fwtest_registered_##suite##_##name =                         \
      ::fwtest::register_test(&fwtest_case_##suite##_##name);                                     \
  static void fwtest_##suite##_##name()

#define FWTEST_CMP(a, b, op, text)                                            \
  do {                                                                        \
    const auto& fwtest_a = (a);                                               \
    const auto& fwtest_b = (b);                                               \
    if (!(fwtest_a op fwtest_b)) {                                            \
      ::fwtest::fail(__FILE__, __LINE__, text, ::fwtest::as_double(fwtest_a), \
                     ::fwtest::as_double(fwtest_b));                          \
    }                                                                         \
  } while (0)
#define FW_EXPECT_TRUE(c)                                       \
  do {                                                          \
    if (!(c)) ::fwtest::fail(__FILE__, __LINE__, #c, 0.0, 0.0); \
  } while (0)
#define FW_EXPECT_FALSE(c)                                            \
  do {                                                                \
    if (c) ::fwtest::fail(__FILE__, __LINE__, "!(" #c ")", 0.0, 0.0); \
  } while (0)
#define FW_EXPECT_EQ(a, b) FWTEST_CMP(a, b, ==, #a " == " #b)
#define FW_EXPECT_NE(a, b) FWTEST_CMP(a, b, !=, #a " != " #b)
#define FW_EXPECT_LT(a, b) FWTEST_CMP(a, b, <, #a " < " #b)
#define FW_EXPECT_LE(a, b) FWTEST_CMP(a, b, <=, #a " <= " #b)
#define FW_EXPECT_GT(a, b) FWTEST_CMP(a, b, >, #a " > " #b)
#define FW_EXPECT_GE(a, b) FWTEST_CMP(a, b, >=, #a " >= " #b)
#define FW_EXPECT_NEAR(a, b, tol)                                                            \
  do {                                                                                       \
    const double fwtest_a = static_cast<double>(a);                                          \
    const double fwtest_b = static_cast<double>(b);                                          \
    const double fwtest_d = fwtest_a > fwtest_b ? fwtest_a - fwtest_b : fwtest_b - fwtest_a; \
    if (!(fwtest_d <= static_cast<double>(tol))) {                                           \
      ::fwtest::fail(__FILE__, __LINE__, "|" #a " - " #b "| <= " #tol, fwtest_a, fwtest_b);  \
    }                                                                                        \
  } while (0)
#define FW_ASSERT_TRUE(c)                               \
  do {                                                  \
    if (!(c)) {                                         \
      ::fwtest::fail(__FILE__, __LINE__, #c, 0.0, 0.0); \
      return;                                           \
    }                                                   \
  } while (0)
#endif
