#include "protocol_docs.hpp"

#include <cstdio>
#include <stdexcept>

#include "granular/protocol/codec.hpp"
#include "granular/protocol/version.hpp"

namespace granular::protocol::docs {
namespace {

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string hex(unsigned v, int width) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*X", width, v);
  return buf;
}

const char* sender(const MessageDescriptor& m) {
  return m.direction == Direction::board_to_host ? "BOARD" : "HOST";
}
const char* receiver(const MessageDescriptor& m) {
  return m.direction == Direction::board_to_host ? "HOST" : "BOARD";
}

std::string sentence(const char* text) {
  std::string out = text;
  if (!out.empty() && out[0] >= 'a' && out[0] <= 'z')
    out[0] = static_cast<char>(out[0] - 'a' + 'A');
  return out;
}

std::string values_text(const SignalDescriptor& s) {
  std::string out;
  for (std::uint8_t i = 0; i < s.value_count; ++i) {
    if (i != 0) out += ", ";
    out += std::to_string(s.values[i].value) + " " + s.values[i].name;
  }
  return out;
}

}  // namespace

std::string generate_dbc(std::uint8_t node_id) {
  if (node_id > kMaxNodeId) throw std::invalid_argument("generate_dbc: node id above 15");
  std::string out;
  out += "VERSION \"granular protocol " + std::to_string(kProtocolVersionMajor) + "." +
         std::to_string(kProtocolVersionMinor) + "\"\n\n";
  out += "NS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\n";
  out += "BS_:\n\n";
  out += "BU_: HOST BOARD\n\n";
  for (const MessageDescriptor& m : kMessages) {
    out += "BO_ " + std::to_string(make_id(m.kind, node_id)) + " " + m.name + ": " +
           std::to_string(m.length) + " " + sender(m) + "\n";
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const SignalDescriptor& s = m.signals[i];
      out += " SG_ " + std::string(s.name) + " : " + std::to_string(s.start_bit) + "|" +
             std::to_string(s.bit_length) + "@1" + (s.is_signed ? "-" : "+") + " (" +
             number(s.factor) + "," + number(s.offset) + ") [" +
             number(static_cast<double>(s.min_raw) * s.factor + s.offset) + "|" +
             number(static_cast<double>(s.max_raw) * s.factor + s.offset) + "] \"" + s.unit +
             "\" " + receiver(m) + "\n";
    }
    out += "\n";
  }
  out +=
      "CM_ \"Generated from shared/include/granular/protocol/descriptors.hpp by "
      "granular_protocol_gen (build target dbc); do not edit. Identifiers for node id " +
      std::to_string(node_id) + ": id = function_code * 16 + node_id.\";\n";
  for (const MessageDescriptor& m : kMessages) {
    const std::string id = std::to_string(make_id(m.kind, node_id));
    out += "CM_ BO_ " + id + " \"" + m.comment + "\";\n";
    for (std::uint8_t i = 0; i < m.signal_count; ++i)
      out += "CM_ SG_ " + id + " " + m.signals[i].name + " \"" + m.signals[i].comment + "\";\n";
  }
  out += "\n";
  for (const MessageDescriptor& m : kMessages) {
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const SignalDescriptor& s = m.signals[i];
      if (s.value_count == 0) continue;
      out += "VAL_ " + std::to_string(make_id(m.kind, node_id)) + " " + s.name;
      for (std::uint8_t v = 0; v < s.value_count; ++v)
        out += " " + std::to_string(s.values[v].value) + " \"" + s.values[v].name + "\"";
      out += " ;\n";
    }
  }
  return out;
}

/// `text` as lines of at most `width` columns, broken between words (a word longer than
/// `width` stands on a line of its own).
std::string wrapped(const std::string& text, std::size_t width) {
  std::string out;
  std::size_t line = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(' ', start);
    if (end == std::string::npos) end = text.size();
    const std::size_t word = end - start;
    if (line != 0 && line + 1 + word > width) {
      out += '\n';
      line = 0;
    } else if (line != 0) {
      out += ' ';
      ++line;
    }
    out.append(text, start, word);
    line += word;
    start = end + 1;
  }
  return out;
}

std::string generate_message_tables() {
  std::string out;
  out += "### Overview\n\n";
  out += "| function code | id (node n) | message | direction | length | purpose |\n";
  out += "| --- | --- | --- | --- | --- | --- |\n";
  for (const MessageDescriptor& m : kMessages) {
    out += "| " + hex(m.function_code, 2) + " | " +
           hex(static_cast<unsigned>(m.function_code) << kNodeIdBits, 3) + " + n | [" + m.name +
           "](#" + m.name + ") | " +
           (m.direction == Direction::board_to_host ? "board -> host" : "host -> board") + " | " +
           std::to_string(m.length) + " | " + m.comment + " |\n";
  }
  for (const MessageDescriptor& m : kMessages) {
    out += "\n### " + std::string(m.name) + "\n\n";
    out += "<a id=\"" + std::string(m.name) + "\"></a>\n";
    out +=
        wrapped("Function code " + hex(m.function_code, 2) + ", id " +
                    hex(static_cast<unsigned>(m.function_code) << kNodeIdBits, 3) + " + node id, " +
                    (m.direction == Direction::board_to_host ? "board -> host" : "host -> board") +
                    ", exactly " + std::to_string(m.length) + " data byte" +
                    (m.length == 1 ? "" : "s") +
                    (m.is_command ? ", a command (answered by Ack)" : "") + ". " +
                    sentence(m.comment) + ".",
                100) +
        "\n\n";
    out += "| signal | bits | type | raw range | scaling | unit | meaning |\n";
    out += "| --- | --- | --- | --- | --- | --- | --- |\n";
    for (std::uint8_t i = 0; i < m.signal_count; ++i) {
      const SignalDescriptor& s = m.signals[i];
      const unsigned last = static_cast<unsigned>(s.start_bit) + s.bit_length - 1U;
      std::string bits = s.bit_length == 1
                             ? std::to_string(s.start_bit)
                             : std::to_string(s.start_bit) + ".." + std::to_string(last);
      std::string type = std::string(s.is_signed ? "int" : "uint") + std::to_string(s.bit_length);
      if (s.bit_length == 1) type = "flag";
      std::string meaning = s.comment;
      if (s.value_count != 0) meaning += " (" + values_text(s) + ")";
      out +=
          "| " + std::string(s.name) + " | " + bits + " | " + type + " | " +
          std::to_string(s.min_raw) + " .. " + std::to_string(s.max_raw) + " | " +
          (s.factor == 1.0 && s.offset == 0.0 ? std::string("1") : number(s.factor) + " per bit") +
          " | " + (s.unit[0] != '\0' ? s.unit : "-") + " | " + meaning + " |\n";
    }
  }
  return out;
}

std::string splice_generated(const std::string& document, const std::string& tables) {
  const std::size_t begin = document.find(kBeginMarker);
  const std::size_t end = document.find(kEndMarker);
  if (begin == std::string::npos || end == std::string::npos || end < begin)
    throw std::invalid_argument("protocol document lacks the generated-table markers");
  const std::size_t after_begin = begin + std::string(kBeginMarker).size();
  return document.substr(0, after_begin) + "\n" + tables + document.substr(end);
}

}  // namespace granular::protocol::docs
