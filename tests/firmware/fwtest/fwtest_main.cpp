// fwtest's runner for the target: runs every registered test, prints one line per test
// (semihosting stdout) and returns the number of failed tests (QEMU's exit code).
#include <cstdio>

#include "fwtest.hpp"

namespace fwtest {
namespace {
TestCase* first = nullptr;
TestCase* last = nullptr;
int failures_in_current = 0;
}  // namespace

bool register_test(TestCase* test) {
  if (last == nullptr) {
    first = test;
  } else {
    last->next = test;
  }
  last = test;
  return true;
}

void fail(const char* file, int line, const char* expression, double a, double b) {
  ++failures_in_current;
  std::printf("  %s:%d: FAILED %s (values %.9g, %.9g)\n", file, line, expression, a, b);
}

int run_all() {
  int failed = 0;
  int count = 0;
  for (TestCase* t = first; t != nullptr; t = t->next) {
    failures_in_current = 0;
    t->function();
    ++count;
    if (failures_in_current != 0) ++failed;
    std::printf("[%s] %s.%s\n", failures_in_current == 0 ? "  OK  " : "FAILED", t->suite, t->name);
  }
  std::printf("%d tests, %d failed\n", count, failed);
  return failed;
}

}  // namespace fwtest

int main() {
  return fwtest::run_all();
}
