// The committed DBC and the message tables of PROTOCOL.md must be exactly what the message
// table generates. On failure: `cmake --build --preset host --target dbc` and commit.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "granular/protocol/codec.hpp"
#include "protocol_docs.hpp"

namespace granular::protocol::docs {
namespace {

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(GeneratedFiles, CommittedDbcMatchesTheDefinitions) {
  const std::string committed = read(GRANULAR_SOURCE_DIR "/shared/granular.dbc");
  EXPECT_TRUE(committed == generate_dbc())
      << "shared/granular.dbc is stale: run the `dbc` build target and commit";
}

TEST(GeneratedFiles, ProtocolDocumentTablesMatchTheDefinitions) {
  const std::string committed = read(GRANULAR_SOURCE_DIR "/shared/PROTOCOL.md");
  EXPECT_TRUE(committed == splice_generated(committed, generate_message_tables()))
      << "shared/PROTOCOL.md message tables are stale: run the `dbc` build target and commit";
}

TEST(GeneratedFiles, DbcDescribesEveryMessageAndSignal) {
  const std::string dbc = generate_dbc(1);
  for (const MessageDescriptor& m : kMessages) {
    const std::string bo = "BO_ " + std::to_string(make_id(m.kind, 1)) + " " + m.name + ": " +
                           std::to_string(m.length);
    EXPECT_NE(dbc.find(bo), std::string::npos) << bo;
  }
  EXPECT_NE(dbc.find(" SG_ mass_ug : 0|32@1- (0.001,0) [-2147483.648|2147483.647] \"mg\" HOST"),
            std::string::npos);
  EXPECT_NE(dbc.find(" SG_ on_time_100us : 16|16@1+ (0.1,0) [0.1|6553.5] \"ms\" BOARD"),
            std::string::npos);
  // Another node id shifts every identifier.
  EXPECT_NE(generate_dbc(2).find("BO_ 130 ScaleTelemetry: 8 BOARD"), std::string::npos);
  EXPECT_THROW((void)generate_dbc(16), std::invalid_argument);
}

TEST(GeneratedFiles, SpliceNeedsBothMarkers) {
  EXPECT_THROW((void)splice_generated("no markers", "x"), std::invalid_argument);
  const std::string doc = std::string("a\n") + kBeginMarker + "\nold\n" + kEndMarker + "\nb\n";
  EXPECT_EQ(splice_generated(doc, "new\n"),
            std::string("a\n") + kBeginMarker + "\nnew\n" + kEndMarker + "\nb\n");
}

}  // namespace
}  // namespace granular::protocol::docs
