// MT-SICS framing and the response parser: every response kind, units, garbage.
#include <gtest/gtest.h>

#include <string>

#include "granular/balance/protocol.hpp"

using namespace granular::balance;

namespace {

Response parsed(const std::string& line) {
  auto r = parse_response(line);
  EXPECT_TRUE(r.has_value()) << line;
  return r.value_or(Response{});
}

}  // namespace

TEST(BalanceProtocol, StableAndDynamicWeightsInGramsAndMilligrams) {
  Response r = parsed("S S     12.3456 g");
  EXPECT_EQ(r.kind, ResponseKind::weight_stable);
  EXPECT_DOUBLE_EQ(*r.value, 12.3456);
  EXPECT_EQ(r.unit, "g");
  EXPECT_NEAR(*to_mg(*r.value, r.unit), 12345.6, 1e-9);

  r = parsed("S D      -0.0012 g");
  EXPECT_EQ(r.kind, ResponseKind::weight_dynamic);
  EXPECT_NEAR(*to_mg(*r.value, r.unit), -1.2, 1e-12);

  r = parsed("S S   150.3 mg");
  EXPECT_EQ(r.kind, ResponseKind::weight_stable);
  EXPECT_DOUBLE_EQ(*to_mg(*r.value, r.unit), 150.3);

  r = parsed("S S 1.0 kg");  // well-formed, but not a unit the client converts
  EXPECT_FALSE(to_mg(*r.value, r.unit).has_value());
}

TEST(BalanceProtocol, StatusOnlyWeightAnswersAndErrors) {
  EXPECT_EQ(parsed("S I").kind, ResponseKind::weight_not_possible);
  EXPECT_EQ(parsed("S +").kind, ResponseKind::overload);
  EXPECT_EQ(parsed("S -").kind, ResponseKind::underload);
  EXPECT_EQ(parsed("ES").kind, ResponseKind::syntax_error);
  EXPECT_EQ(parsed("ET").kind, ResponseKind::transmission_error);
  EXPECT_EQ(parsed("EL").kind, ResponseKind::logical_error);
}

TEST(BalanceProtocol, ZeroTareAndIdentificationAnswers) {
  EXPECT_EQ(parsed("Z A").kind, ResponseKind::done);
  EXPECT_EQ(parsed("Z I").kind, ResponseKind::not_executable);
  EXPECT_EQ(parsed("Z +").kind, ResponseKind::over_range);
  EXPECT_EQ(parsed("Z -").kind, ResponseKind::under_range);
  EXPECT_EQ(parsed("TAC A").kind, ResponseKind::done);
  Response t = parsed("T S     25.1000 g");
  EXPECT_EQ(t.kind, ResponseKind::tare_stable);
  EXPECT_DOUBLE_EQ(*t.value, 25.1);
  Response i2 = parsed("I2 A \"XPR226DR 220.0000 g\"");
  EXPECT_EQ(i2.kind, ResponseKind::done);
  ASSERT_EQ(i2.texts.size(), 1u);
  EXPECT_EQ(i2.texts[0], "XPR226DR 220.0000 g");
  Response i4 = parsed("I4 A \"B123456789\"");
  EXPECT_EQ(i4.command, "I4");
  ASSERT_EQ(i4.texts.size(), 1u);
  EXPECT_EQ(i4.texts[0], "B123456789");
}

TEST(BalanceProtocol, GarbageIsNeverAWeight) {
  for (const std::string line : {"",
                                 " ",
                                 "S",
                                 "S S",
                                 "S S g",
                                 "S S 12.3",
                                 "S S 12..3 g",
                                 "S S 1e3 g",
                                 "S S nan g",
                                 "S S inf g",
                                 "S S 0x10 g",
                                 "S S --1 g",
                                 "S S 1.2.3 g",
                                 "S S 12.3 g extra",
                                 "S X 1.0 g",
                                 "s s 1.0 g",
                                 "S D 12.3 \"g\"",
                                 "S S 1.0 g\x01",
                                 "S S \xff 1.0 g",
                                 "I4 A \"unterminated",
                                 "ES ES",
                                 "S I 1.0 g",
                                 "S + 3",
                                 "\"S\" S 1.0 g",
                                 "S S 1.0 g\"x\"",
                                 "S S - g",
                                 "S S . g",
                                 "S S 12345678901234567 g"}) {
    const auto r = parse_response(line);
    const bool weight =
        r && (r->kind == ResponseKind::weight_stable || r->kind == ResponseKind::weight_dynamic);
    EXPECT_FALSE(weight) << "'" << line << "'";
    EXPECT_FALSE(r.has_value()) << "'" << line << "'";
  }
}

TEST(BalanceProtocol, LinesSplitAtCrLfAcrossChunksAndOverlongLinesAreDropped) {
  LineSplitter s(16);
  s.feed("S S  1.0");
  EXPECT_FALSE(s.next_line().has_value());
  s.feed("000 g\r\nZ A\r\n");
  EXPECT_EQ(s.next_line().value(), "S S  1.0000 g");
  EXPECT_EQ(s.next_line().value(), "Z A");
  EXPECT_FALSE(s.next_line().has_value());
  s.feed(std::string(40, 'x'));
  s.feed("xx\r\nES\n");
  EXPECT_EQ(s.next_line().value(), "ES");  // a bare LF ends a line too
  EXPECT_EQ(s.overlong_lines(), 1u);
  s.feed(std::string(16, 'y') + "\r\n");  // exactly the bound: kept
  EXPECT_EQ(s.next_line().value(), std::string(16, 'y'));
}

TEST(BalanceProtocol, GramsPrintedAtTenthOfAMilligram) {
  EXPECT_EQ(format_grams(12345.6), "   12.3456");
  EXPECT_EQ(format_grams(-1.24), "   -0.0012");
  EXPECT_EQ(format_grams(-0.04), "    0.0000");
  EXPECT_EQ(parse_response("S S " + format_grams(150.05) + " g")->kind,
            ResponseKind::weight_stable);
}
