// granular_protocol_gen: writes the DBC and the message tables of the protocol document
// from the message table.
//   granular_protocol_gen --dbc shared/granular.dbc --doc shared/PROTOCOL.md [--node N]
// Exit 0 on success, 2 on bad arguments, 1 if a file cannot be read or written.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>

#include "protocol_docs.hpp"

namespace {

bool write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  std::string dbc_path;
  std::string doc_path;
  int node_id = granular::protocol::kDefaultNodeId;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "--dbc" || arg == "--doc" || arg == "--node") && i + 1 < argc) {
      const std::string value = argv[++i];
      if (arg == "--dbc")
        dbc_path = value;
      else if (arg == "--doc")
        doc_path = value;
      else
        node_id = std::atoi(value.c_str());
    } else {
      std::fprintf(stderr, "usage: %s [--dbc FILE] [--doc PROTOCOL.md] [--node 0..15]\n", argv[0]);
      return 2;
    }
  }
  if (node_id < 0 || node_id > granular::protocol::kMaxNodeId) {
    std::fprintf(stderr, "--node must be 0..15\n");
    return 2;
  }
  try {
    if (!dbc_path.empty() && !write_file(dbc_path, granular::protocol::docs::generate_dbc(
                                                       static_cast<std::uint8_t>(node_id)))) {
      std::fprintf(stderr, "cannot write %s\n", dbc_path.c_str());
      return 1;
    }
    if (!doc_path.empty()) {
      std::ifstream in(doc_path, std::ios::binary);
      if (!in) {
        std::fprintf(stderr, "cannot read %s\n", doc_path.c_str());
        return 1;
      }
      std::stringstream text;
      text << in.rdbuf();
      const std::string updated = granular::protocol::docs::splice_generated(
          text.str(), granular::protocol::docs::generate_message_tables());
      if (!write_file(doc_path, updated)) {
        std::fprintf(stderr, "cannot write %s\n", doc_path.c_str());
        return 1;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", doc_path.c_str(), e.what());
    return 1;
  }
  return 0;
}
