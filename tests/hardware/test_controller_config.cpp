// The robot controller's side that the product ships (host/hardware/controller: the RAPID
// module and the RobotWare 6 configuration files) against the example cell file and the
// host's own constants: they must agree on the UDPUC device, the EGM port, the sample rate,
// the convergence bands and the comm timeout. The files are read where an installed tree
// has them (data_directory(): in the build tree, links to the source folders).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "granular/common/data_directory.hpp"
#include "granular/motion/primitives.hpp"
#include "granular/motion/trajectory.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace fs = std::filesystem;
namespace gsv = granular::supervisor;

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

// ---- RAPID -------------------------------------------------------------------------------

struct Token {
  enum Kind { name, number, text, symbol } kind;
  std::string value;  // a name as written, a number's digits, a string's contents, a symbol
  int line;
};

/// RAPID's tokens: names, numbers, strings, the symbols; `!` comments to the line's end.
/// Throws std::runtime_error on an unterminated string or a character RAPID has no use for.
std::vector<Token> tokenize_rapid(const std::string& src) {
  std::vector<Token> out;
  int line = 1;
  for (std::size_t i = 0; i < src.size();) {
    const char c = src[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '!') {
      while (i < src.size() && src[i] != '\n') ++i;
    } else if (c == '"') {
      std::size_t j = i + 1;
      while (j < src.size() && src[j] != '"' && src[j] != '\n') ++j;
      if (j >= src.size() || src[j] != '"')
        throw std::runtime_error("line " + std::to_string(line) + ": unterminated string");
      out.push_back({Token::text, src.substr(i + 1, j - i - 1), line});
      i = j + 1;
    } else if (std::isalpha(static_cast<unsigned char>(c))) {
      std::size_t j = i;
      while (j < src.size() &&
             (std::isalnum(static_cast<unsigned char>(src[j])) != 0 || src[j] == '_'))
        ++j;
      out.push_back({Token::name, src.substr(i, j - i), line});
      i = j;
    } else if (std::isdigit(static_cast<unsigned char>(c)) ||
               (c == '.' && i + 1 < src.size() &&
                std::isdigit(static_cast<unsigned char>(src[i + 1])))) {
      std::size_t j = i;
      while (j < src.size() &&
             (std::isdigit(static_cast<unsigned char>(src[j])) != 0 || src[j] == '.'))
        ++j;
      out.push_back({Token::number, src.substr(i, j - i), line});
      i = j;
    } else if (src.compare(i, 2, ":=") == 0 || src.compare(i, 2, "<>") == 0 ||
               src.compare(i, 2, "<=") == 0 || src.compare(i, 2, ">=") == 0) {
      out.push_back({Token::symbol, src.substr(i, 2), line});
      i += 2;
    } else if (std::string("\\,;:=[](){}+-*/<>").find(c) != std::string::npos) {
      out.push_back({Token::symbol, std::string(1, c), line});
      ++i;
    } else {
      throw std::runtime_error("line " + std::to_string(line) + ": unexpected character '" +
                               std::string(1, c) + "'");
    }
  }
  return out;
}

/// One instruction call: `Name pos1, pos2 \Opt:=value \Flag;`.
struct Call {
  std::string routine;  // the PROC it is in
  bool in_error_handler = false;
  bool in_loop = false;
  std::vector<std::string> positional;                          // tokens joined
  std::map<std::string, std::optional<std::string>> optional_;  // upper-case name -> value
};

struct RapidModule {
  std::string name;
  std::map<std::string, std::string> constants;    // CONST name -> value (tokens joined)
  std::map<std::string, std::string> const_types;  // CONST name -> data type
  std::map<std::string, std::string> variables;    // VAR name -> data type
  std::map<std::string, std::vector<Call>> calls;  // upper-case instruction -> its calls
  std::set<std::string> procs;
  std::map<std::string, std::set<std::string>> proc_calls;     // PROC -> names it calls
  std::map<std::string, std::set<std::string>> handler_words;  // PROC -> names in its ERROR
};

/// Parses the module as far as the checks need, and checks its block structure: MODULE ..
/// ENDMODULE around PROCs, PROC .. [ERROR ..] ENDPROC, IF .. THEN .. ENDIF, WHILE .. DO ..
/// ENDWHILE, FOR .. DO .. ENDFOR, TEST .. ENDTEST, every statement ended by ';'. Throws
/// std::runtime_error naming the line of the first thing that is not RAPID.
RapidModule parse_rapid(const std::string& src) {
  const std::vector<Token> t = tokenize_rapid(src);
  RapidModule m;
  std::size_t i = 0;
  auto fail = [&](const std::string& what) -> void {
    const int line = i < t.size() ? t[i].line : (t.empty() ? 0 : t.back().line);
    throw std::runtime_error("RAPID line " + std::to_string(line) + ": " + what);
  };
  auto word = [&](std::size_t k) { return k < t.size() ? upper(t[k].value) : std::string(); };
  auto expect = [&](const std::string& w) {
    if (word(i) != w) fail("expected " + w + ", found '" + (i < t.size() ? t[i].value : "") + "'");
    ++i;
  };
  // Tokens up to the next ';' at bracket depth 0 (the ';' is consumed).
  auto until_semicolon = [&]() {
    std::vector<Token> out;
    int depth = 0;
    for (; i < t.size(); ++i) {
      const std::string& v = t[i].value;
      if (t[i].kind == Token::symbol && (v == "[" || v == "(")) ++depth;
      if (t[i].kind == Token::symbol && (v == "]" || v == ")")) --depth;
      if (t[i].kind == Token::symbol && v == ";" && depth == 0) {
        ++i;
        return out;
      }
      out.push_back(t[i]);
    }
    fail("a statement is not ended by ';'");
    return out;
  };
  auto join = [](const std::vector<Token>& ts, std::size_t from, std::size_t to) {
    std::string s;
    for (std::size_t k = from; k < to; ++k) s += ts[k].value;
    return s;
  };

  expect("MODULE");
  if (i >= t.size() || t[i].kind != Token::name) fail("MODULE needs a name");
  m.name = t[i++].value;
  if (word(i) == "(") fail("a program module, not a system module, is expected");

  // Module-level data declarations, then routines.
  while (i < t.size() && word(i) != "ENDMODULE") {
    std::size_t start = i;
    if (word(i) == "LOCAL" || word(i) == "TASK") ++i;
    const std::string kind = word(i);
    if (kind == "CONST" || kind == "VAR" || kind == "PERS") {
      ++i;
      const std::vector<Token> decl = until_semicolon();
      if (decl.size() < 2 || decl[0].kind != Token::name || decl[1].kind != Token::name)
        fail("a declaration needs a type and a name");
      const std::string type = decl[0].value, name = decl[1].value;
      if (kind == "CONST") {
        if (decl.size() < 4 || decl[2].value != ":=") fail("CONST " + name + " needs := value");
        m.constants[name] = join(decl, 3, decl.size());
        m.const_types[name] = type;
      } else {
        m.variables[name] = type;
      }
      continue;
    }
    if (kind != "PROC") {
      i = start;
      fail("expected a declaration or a PROC, found '" + t[i].value + "'");
    }
    ++i;
    if (i >= t.size() || t[i].kind != Token::name) fail("PROC needs a name");
    const std::string proc = t[i++].value;
    m.procs.insert(proc);
    expect("(");
    while (i < t.size() && word(i) != ")") ++i;  // no parameters are used; skip any
    expect(")");
    // The body: a stack of open blocks.
    std::vector<std::string> blocks;
    bool in_handler = false;
    while (i < t.size() && !(blocks.empty() && word(i) == "ENDPROC")) {
      const std::string w = word(i);
      if (w == "ERROR" && blocks.empty()) {
        if (in_handler) fail("a second ERROR in " + proc);
        in_handler = true;
        ++i;
        continue;
      }
      if (w == "IF") {
        ++i;
        while (i < t.size() && word(i) != "THEN" && word(i) != ";") {
          if (t[i].kind == Token::name && in_handler) m.handler_words[proc].insert(t[i].value);
          ++i;
        }
        if (word(i) == "THEN") {
          ++i;
          blocks.push_back("IF");
        } else {
          ++i;  // a one-line IF ... statement;
        }
        continue;
      }
      if (w == "ELSEIF") {
        if (blocks.empty() || blocks.back() != "IF") fail("ELSEIF outside IF");
        while (i < t.size() && word(i) != "THEN") ++i;
        expect("THEN");
        continue;
      }
      if (w == "ELSE") {
        if (blocks.empty() || blocks.back() != "IF") fail("ELSE outside IF");
        ++i;
        continue;
      }
      if (w == "WHILE" || w == "FOR") {
        while (i < t.size() && word(i) != "DO") ++i;
        expect("DO");
        blocks.push_back(w);
        continue;
      }
      if (w == "TEST") {
        until_semicolon();
        fail("TEST is not expected in this module");
      }
      if (w == "ENDIF" || w == "ENDWHILE" || w == "ENDFOR") {
        const std::string opened = w.substr(3);
        if (blocks.empty() || blocks.back() != opened) fail(w + " without " + opened);
        blocks.pop_back();
        ++i;
        continue;
      }
      if (w == "ENDPROC" || w == "ENDMODULE" || w == "PROC" || w == "MODULE")
        fail(w + " inside an open block of " + proc);
      // A statement: an instruction call, an assignment, RETRY / TRYNEXT / RAISE / RETURN.
      const int line = t[i].line;
      std::vector<Token> s = until_semicolon();
      if (s.empty()) continue;
      if (s[0].kind != Token::name) {
        throw std::runtime_error("RAPID line " + std::to_string(line) +
                                 ": a statement must start with a name");
      }
      if (in_handler)
        for (const Token& tok : s)
          if (tok.kind == Token::name) m.handler_words[proc].insert(tok.value);
      if (s.size() > 1 && s[1].value == ":=") continue;  // an assignment
      Call call;
      call.routine = proc;
      call.in_error_handler = in_handler;
      call.in_loop = std::find(blocks.begin(), blocks.end(), "WHILE") != blocks.end();
      m.proc_calls[proc].insert(s[0].value);
      // Arguments: positional ones separated by ',', optional ones introduced by '\'.
      std::size_t k = 1;
      while (k < s.size()) {
        if (s[k].value == ",") {
          ++k;
          continue;
        }
        if (s[k].value == "\\") {
          if (k + 1 >= s.size() || s[k + 1].kind != Token::name) {
            throw std::runtime_error("RAPID line " + std::to_string(line) +
                                     ": '\\' must name an optional argument");
          }
          const std::string opt = upper(s[k + 1].value);
          k += 2;
          if (k < s.size() && s[k].value == ":=") {
            std::size_t e = ++k;
            int depth = 0;
            while (e < s.size() && !(depth == 0 && (s[e].value == "\\" || s[e].value == ","))) {
              if (s[e].value == "[" || s[e].value == "(") ++depth;
              if (s[e].value == "]" || s[e].value == ")") --depth;
              ++e;
            }
            call.optional_[opt] = join(s, k, e);
            k = e;
          } else {
            call.optional_[opt] = std::nullopt;
          }
          continue;
        }
        std::size_t e = k;
        int depth = 0;
        while (e < s.size() && !(depth == 0 && (s[e].value == "\\" || s[e].value == ","))) {
          if (s[e].value == "[" || s[e].value == "(") ++depth;
          if (s[e].value == "]" || s[e].value == ")") --depth;
          ++e;
        }
        call.positional.push_back(s[k].kind == Token::text ? "\"" + join(s, k, e) + "\""
                                                           : join(s, k, e));
        k = e;
      }
      m.calls[upper(s[0].value)].push_back(call);
    }
    if (!blocks.empty()) fail(blocks.back() + " is not closed in " + proc);
    expect("ENDPROC");
  }
  expect("ENDMODULE");
  if (i != t.size()) fail("text after ENDMODULE");
  return m;
}

// ---- RobotWare configuration files (.cfg) --------------------------------------------------

struct CfgFile {
  std::string domain;  // SIO, MOC, ...
  int robotware_major = 0;
  /// Type (COM_TRP, EXT_MOTION_DATA, ...) -> its instances, each attribute -> value (a flag:
  /// empty). Attribute names as written (case matters to the controller).
  std::map<std::string, std::vector<std::map<std::string, std::string>>> types;
};

/// Reads a configuration file: the first line "DOMAIN:CFG_1.0:MAJOR:MINOR::", '#' comment
/// lines, "TYPE:" lines, instances of "-Attribute value" pairs (a line ending in '\'
/// continues) separated by blank lines. Throws std::runtime_error on anything else.
CfgFile parse_cfg(const std::string& text) {
  CfgFile f;
  std::istringstream in(text);
  std::string header;
  std::getline(in, header);
  const std::regex header_re(R"(^([A-Z]+):CFG_1\.0:(\d+):(\d+)::\s*$)");
  std::smatch hm;
  if (!std::regex_match(header, hm, header_re))
    throw std::runtime_error("not a configuration file header: " + header);
  f.domain = hm[1];
  f.robotware_major = std::stoi(hm[2]);
  // Logical lines: continuations joined; blank lines end an instance.
  std::vector<std::string> lines;
  std::string line, pending;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (pending.empty() && !line.empty() && line[0] == '#') {
      lines.emplace_back();  // a comment separates like a blank line
      continue;
    }
    if (!line.empty() && line.back() == '\\') {
      pending += line.substr(0, line.size() - 1) + " ";
      continue;
    }
    lines.push_back(pending + line);
    pending.clear();
  }
  if (!pending.empty()) throw std::runtime_error("the file ends inside a continued line");
  std::string type;
  const std::regex type_re(R"(^([A-Z_]+):\s*$)");
  for (const std::string& l : lines) {
    if (l.find_first_not_of(" \t") == std::string::npos) continue;
    std::smatch tm;
    if (std::regex_match(l, tm, type_re)) {
      type = tm[1];
      f.types[type];
      continue;
    }
    if (type.empty()) throw std::runtime_error("an instance before any type: " + l);
    std::map<std::string, std::string> attrs;
    std::size_t p = 0;
    auto skip_space = [&] {
      while (p < l.size() && std::isspace(static_cast<unsigned char>(l[p]))) ++p;
    };
    skip_space();
    while (p < l.size()) {
      if (l[p] != '-' || p + 1 >= l.size() || !std::isalpha(static_cast<unsigned char>(l[p + 1])))
        throw std::runtime_error("expected -Attribute in: " + l);
      std::size_t e = p + 1;
      while (e < l.size() && (std::isalnum(static_cast<unsigned char>(l[e])) || l[e] == '_')) ++e;
      const std::string name = l.substr(p + 1, e - p - 1);
      p = e;
      skip_space();
      std::string value;
      if (p < l.size() && l[p] == '"') {
        const std::size_t close = l.find('"', p + 1);
        if (close == std::string::npos) throw std::runtime_error("unterminated string in: " + l);
        value = l.substr(p + 1, close - p - 1);
        p = close + 1;
      } else if (p < l.size() && !(l[p] == '-' && p + 1 < l.size() &&
                                   std::isalpha(static_cast<unsigned char>(l[p + 1])))) {
        e = p;
        while (e < l.size() && !std::isspace(static_cast<unsigned char>(l[e]))) ++e;
        value = l.substr(p, e - p);
        p = e;
      }
      if (attrs.count(name)) throw std::runtime_error("attribute -" + name + " twice in: " + l);
      attrs[name] = value;
      skip_space();
    }
    f.types[type].push_back(attrs);
  }
  return f;
}

// ---- The facts the checks compare ---------------------------------------------------------

fs::path controller_dir() {
  return granular::data_directory() / "controller";
}

double to_number(const std::string& s) {
  std::size_t used = 0;
  const double v = std::stod(s, &used);
  if (used != s.size()) throw std::runtime_error("not a number: " + s);
  return v;
}

/// What the controller's side says, each read from the one place it is set.
struct ControllerSide {
  // The RAPID module.
  std::string rapid_device, rapid_ext_config;
  double comm_timeout_s = 0, sample_rate_ms = 0, lp_filter_hz = 0, max_speed_deviation = 0;
  double ramp_in_s = 0, ramp_out_s = 0;
  std::vector<std::pair<double, double>> bands;  // J1..J6 [min, max]
  // SIO.cfg.
  std::string sio_device, sio_remote_address;
  int sio_remote_port = 0;
  // MOC.cfg.
  std::string moc_name;
  double moc_filter_hz = 0, moc_ramp_s = 0;
};

/// The value of a RAPID argument: a constant's value when it names one.
std::string resolve(const RapidModule& m, const std::string& arg) {
  const auto c = m.constants.find(arg);
  return c == m.constants.end() ? arg : c->second;
}

std::string unquote(const std::string& s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
  return s;
}

std::pair<double, double> to_minmax(const std::string& aggregate) {
  static const std::regex re(R"(^\[(-?[0-9.]+),(-?[0-9.]+)\]$)");
  std::smatch mm;
  if (!std::regex_match(aggregate, mm, re))
    throw std::runtime_error("not an egm_minmax [min,max]: " + aggregate);
  return {to_number(mm[1]), to_number(mm[2])};
}

const Call& only_call(const RapidModule& m, const std::string& instruction) {
  const auto it = m.calls.find(upper(instruction));
  if (it == m.calls.end() || it->second.empty())
    throw std::runtime_error("the module never calls " + instruction);
  return it->second.front();
}

std::string required_option(const Call& c, const std::string& name) {
  const auto it = c.optional_.find(upper(name));
  if (it == c.optional_.end() || !it->second)
    throw std::runtime_error("the call lacks \\" + name + ":=");
  return *it->second;
}

ControllerSide read_controller_side(const RapidModule& m, const CfgFile& sio, const CfgFile& moc) {
  ControllerSide s;
  const Call& setup = only_call(m, "EGMSetupUC");
  if (setup.positional.size() != 4) throw std::runtime_error("EGMSetupUC needs 4 arguments");
  s.rapid_ext_config = unquote(resolve(m, setup.positional[2]));
  s.rapid_device = unquote(resolve(m, setup.positional[3]));
  s.comm_timeout_s = to_number(resolve(m, required_option(setup, "CommTimeout")));
  const Call& act = only_call(m, "EGMActJoint");
  s.sample_rate_ms = to_number(resolve(m, required_option(act, "SampleRate")));
  s.lp_filter_hz = to_number(resolve(m, required_option(act, "LpFilter")));
  s.max_speed_deviation = to_number(resolve(m, required_option(act, "MaxSpeedDeviation")));
  for (int j = 1; j <= 6; ++j)
    s.bands.push_back(to_minmax(resolve(m, required_option(act, "J" + std::to_string(j)))));
  const Call& run = only_call(m, "EGMRunJoint");
  s.ramp_in_s = to_number(resolve(m, required_option(run, "RampInTime")));
  s.ramp_out_s = to_number(resolve(m, required_option(run, "RampOutTime")));

  const auto trp = sio.types.find("COM_TRP");
  if (trp == sio.types.end()) throw std::runtime_error("SIO.cfg has no COM_TRP");
  int udpuc = 0;
  for (const auto& inst : trp->second) {
    const auto type = inst.find("Type");
    if (type == inst.end() || type->second != "UDPUC") continue;
    ++udpuc;
    s.sio_device = inst.at("Name");
    s.sio_remote_address = inst.at("RemoteAdress");
    s.sio_remote_port = static_cast<int>(to_number(inst.at("RemotePortNumber")));
  }
  if (udpuc != 1) throw std::runtime_error("SIO.cfg needs exactly one UDPUC transmission protocol");

  const auto ext = moc.types.find("EXT_MOTION_DATA");
  if (ext == moc.types.end() || ext->second.size() != 1)
    throw std::runtime_error("MOC.cfg needs one EXT_MOTION_DATA set");
  const auto& set = ext->second.front();
  s.moc_name = set.at("name");
  s.moc_filter_hz = to_number(set.at("ext_motion_filter_bandwidth"));
  s.moc_ramp_s = to_number(set.at("ramp_time"));
  return s;
}

/// Every disagreement between the controller's side, the cell file and the host, as a
/// sentence; empty when they agree.
std::vector<std::string> disagreements(const ControllerSide& s, const gsv::CellConfig& cell) {
  std::vector<std::string> out;
  auto differ = [&](bool bad, const std::string& what) {
    if (bad) out.push_back(what);
  };
  const auto& r = cell.robot;
  differ(s.rapid_device != s.sio_device,
         "device: the RAPID module uses " + s.rapid_device + ", SIO.cfg defines " + s.sio_device);
  differ(r.egm_device != s.rapid_device, "device: the cell file says " + r.egm_device +
                                             ", the RAPID module uses " + s.rapid_device);
  differ(r.egm_port != s.sio_remote_port,
         "port: the cell file's egm_port is " + std::to_string(r.egm_port) +
             ", SIO.cfg's RemotePortNumber " + std::to_string(s.sio_remote_port));
  const double host_period_ms =
      std::chrono::duration<double, std::milli>(granular::motion::kEgmPeriod).count();
  differ(s.sample_rate_ms != host_period_ms,
         "sample rate: the RAPID module's SampleRate is " + std::to_string(s.sample_rate_ms) +
             " ms, the host streams every " + std::to_string(host_period_ms) + " ms");
  differ(std::fmod(s.sample_rate_ms, 4.0) != 0.0, "sample rate: not a multiple of 4 ms");
  differ(std::abs(r.comm_timeout_s - s.comm_timeout_s) > 1e-9,
         "comm timeout: the cell file says " + std::to_string(r.comm_timeout_s) +
             " s, the RAPID module's CommTimeout is " + std::to_string(s.comm_timeout_s) + " s");
  for (std::size_t j = 0; j < 6; ++j) {
    const double band = r.convergence_band_deg[j];
    differ(std::abs(s.bands[j].first + band) > 1e-9 || std::abs(s.bands[j].second - band) > 1e-9,
           "convergence band J" + std::to_string(j + 1) + ": the cell file says +/-" +
               std::to_string(band) + " deg, the RAPID module [" +
               std::to_string(s.bands[j].first) + ", " + std::to_string(s.bands[j].second) + "]");
  }
  differ(s.rapid_ext_config != s.moc_name, "motion data: the RAPID module names " +
                                               s.rapid_ext_config + ", MOC.cfg defines " +
                                               s.moc_name);
  differ(s.lp_filter_hz != s.moc_filter_hz,
         "filter: the RAPID module's LpFilter and MOC.cfg's "
         "ext_motion_filter_bandwidth differ");
  differ(s.moc_ramp_s != s.ramp_in_s || s.moc_ramp_s != s.ramp_out_s,
         "ramp: MOC.cfg's ramp_time differs from the RAPID module's RampInTime/RampOutTime");
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& line : v) s += line + "\n";
  return s;
}

struct Shipped {
  RapidModule rapid;
  CfgFile sio, moc;
  ControllerSide side;
  gsv::CellConfig cell;
};

Shipped load_shipped() {
  Shipped s;
  s.rapid = parse_rapid(read_text(controller_dir() / "rapid" / "GranularEgm.mod"));
  s.sio = parse_cfg(read_text(controller_dir() / "rw6" / "SIO.cfg"));
  s.moc = parse_cfg(read_text(controller_dir() / "rw6" / "MOC.cfg"));
  s.side = read_controller_side(s.rapid, s.sio, s.moc);
  s.cell = gsv::load_cell_file(granular::data_directory() / "cells" / "hardware-example.yaml");
  return s;
}

}  // namespace

TEST(ControllerConfig, TheDataFolderIsTheSourceFolder) {
  // What an installed tree has under share/granular/controller is this folder.
  EXPECT_TRUE(fs::equivalent(controller_dir(),
                             fs::path(GRANULAR_SOURCE_DIR) / "host" / "hardware" / "controller"));
  for (const char* f : {"README.md", "rapid/GranularEgm.mod", "rw6/SIO.cfg", "rw6/MOC.cfg"})
    EXPECT_TRUE(fs::is_regular_file(controller_dir() / f)) << f;
}

TEST(ControllerConfig, RapidModuleIsWellFormedJointModeEgm) {
  const Shipped s = load_shipped();
  const RapidModule& m = s.rapid;
  EXPECT_EQ(m.name, "GranularEgm") << "the module is named like its file";
  EXPECT_TRUE(m.procs.count("main")) << "the task starts at main";
  ASSERT_TRUE(m.variables.count("egm_id"));
  EXPECT_EQ(m.variables.at("egm_id"), "egmident");

  // Set up: EGMReset, EGMGetId, EGMSetupUC ROB_1, id, set, device \Joint \CommTimeout.
  const Call& setup = only_call(m, "EGMSetupUC");
  EXPECT_EQ(setup.positional[0], "ROB_1");
  EXPECT_EQ(setup.positional[1], "egm_id");
  EXPECT_TRUE(setup.optional_.count("JOINT")) << "joint mode";
  const auto& setup_proc = m.proc_calls.at(setup.routine);
  EXPECT_TRUE(setup_proc.count("EGMReset") && setup_proc.count("EGMGetId"))
      << "the identity is reset and taken where it is set up";

  // Activation: tool0/wobj0, a band per joint, the filter, the rate, the speed bound.
  const Call& act = only_call(m, "EGMActJoint");
  EXPECT_EQ(act.positional, std::vector<std::string>{"egm_id"});
  EXPECT_EQ(required_option(act, "Tool"), "tool0");
  EXPECT_EQ(required_option(act, "WObj"), "wobj0");
  for (int j = 1; j <= 6; ++j) {
    const std::string band = required_option(act, "J" + std::to_string(j));
    ASSERT_TRUE(m.const_types.count(band)) << band;
    EXPECT_EQ(m.const_types.at(band), "egm_minmax") << band;
  }
  EXPECT_TRUE(act.in_loop) << "activated for every session";

  // The session: EGMRunJoint in the loop, all six joints, CondTime and both ramps.
  const Call& run = only_call(m, "EGMRunJoint");
  EXPECT_TRUE(run.in_loop && !run.in_error_handler);
  ASSERT_EQ(run.positional.size(), 2U);
  EXPECT_EQ(run.positional[1], "EGM_STOP_HOLD");
  for (int j = 1; j <= 6; ++j) {
    const auto it = run.optional_.find("J" + std::to_string(j));
    ASSERT_NE(it, run.optional_.end()) << "J" << j << " is guided";
    EXPECT_FALSE(it->second.has_value()) << "\\J" << j << " is a switch";
  }
  EXPECT_GT(to_number(resolve(m, required_option(run, "CondTime"))), 0.0);
  EXPECT_EQ(to_number(resolve(m, required_option(run, "PosCorrGain"))), 1.0);

  // The ERROR handler of the loop's routine: on ERR_UDPUC_COMM, set up again and go on.
  const auto& words = m.handler_words.at(run.routine);
  EXPECT_TRUE(words.count("ERR_UDPUC_COMM")) << "the handler takes the comm timeout";
  EXPECT_TRUE(words.count("TRYNEXT") || words.count("RETRY"));
  EXPECT_TRUE(words.count(setup.routine) || words.count("EGMSetupUC"))
      << "the handler sets EGM up again before it goes on";
  EXPECT_TRUE(words.count("RAISE")) << "other errors are not swallowed";
}

TEST(ControllerConfig, ConfigurationFilesAreForRobotWare6) {
  const Shipped s = load_shipped();
  EXPECT_EQ(s.sio.domain, "SIO");
  EXPECT_EQ(s.sio.robotware_major, 6);
  EXPECT_EQ(s.moc.domain, "MOC");
  EXPECT_EQ(s.moc.robotware_major, 6);
  const std::regex ipv4(R"(^(\d{1,3})\.(\d{1,3})\.(\d{1,3})\.(\d{1,3})$)");
  std::smatch pc, controller;
  ASSERT_TRUE(std::regex_match(s.side.sio_remote_address, pc, ipv4)) << s.side.sio_remote_address;
  ASSERT_TRUE(std::regex_match(s.cell.robot.address, controller, ipv4)) << s.cell.robot.address;
  EXPECT_NE(s.side.sio_remote_address, s.cell.robot.address)
      << "SIO.cfg's remote address is the cell PC's, the cell file's the controller's";
  for (std::size_t octet = 1; octet <= 3; ++octet)
    EXPECT_EQ(pc[octet].str(), controller[octet].str())
        << "the example puts the cell PC and the controller on one /24 network";
  EXPECT_TRUE(s.moc.types.at("EXT_MOTION_DATA").front().count("ext_motion_level"));
}

TEST(ControllerConfig, ModuleConfigurationAndExampleCellFileAgree) {
  const Shipped s = load_shipped();
  EXPECT_FALSE(s.cell.simulated());
  const auto problems = disagreements(s.side, s.cell);
  EXPECT_TRUE(problems.empty()) << joined(problems);
  EXPECT_EQ(s.side.sio_remote_port, s.cell.robot.egm_port);
}

TEST(ControllerConfig, CellFileDefaultsAreTheShippedModules) {
  // A cell file without the optional keys describes a controller set up as shipped.
  const Shipped s = load_shipped();
  gsv::CellConfig defaults = s.cell;
  defaults.robot = gsv::RobotConfig{};
  defaults.robot.egm_port = s.cell.robot.egm_port;  // required in every cell file
  const auto problems = disagreements(s.side, defaults);
  EXPECT_TRUE(problems.empty()) << joined(problems);
  // So does the built-in simulated cell's port.
  EXPECT_EQ(gsv::builtin_simulated_cell().robot.egm_port, s.side.sio_remote_port);
}

TEST(ControllerConfig, SpeedBoundLiesAboveWhatTheHostPlans) {
  const Shipped s = load_shipped();
  const auto settings = granular::motion::PrimitiveSettings::load(granular::data_directory() /
                                                                  "motion" / "primitives.yaml");
  const auto& speeds = settings.robot_limits.max_speed_deg_per_s;
  EXPECT_GT(s.side.max_speed_deviation, *std::max_element(speeds.begin(), speeds.end()));
}

TEST(ControllerConfig, EachDisagreementIsFound) {
  const Shipped s = load_shipped();
  auto found = [&](ControllerSide side, gsv::CellConfig cell, const std::string& topic) {
    const auto problems = disagreements(side, cell);
    return std::any_of(problems.begin(), problems.end(),
                       [&](const std::string& p) { return p.rfind(topic, 0) == 0; });
  };
  gsv::CellConfig cell = s.cell;
  cell.robot.egm_port = 6511;
  EXPECT_TRUE(found(s.side, cell, "port"));
  cell = s.cell;
  cell.robot.egm_device = "ROB_1";
  EXPECT_TRUE(found(s.side, cell, "device"));
  cell = s.cell;
  cell.robot.comm_timeout_s = 2.0;
  EXPECT_TRUE(found(s.side, cell, "comm timeout"));
  cell = s.cell;
  cell.robot.convergence_band_deg[4] = 0.5;
  EXPECT_TRUE(found(s.side, cell, "convergence band J5"));
  ControllerSide side = s.side;
  side.sample_rate_ms = 8;
  EXPECT_TRUE(found(side, s.cell, "sample rate"));
  side = s.side;
  side.sio_device = "UCdevice";
  EXPECT_TRUE(found(side, s.cell, "device"));
  side = s.side;
  side.moc_name = "default";
  EXPECT_TRUE(found(side, s.cell, "motion data"));
}

TEST(ControllerConfig, ParsersRefuseWhatIsNotRapidOrCfg) {
  EXPECT_THROW(parse_rapid("MODULE M\n PROC main()\n  WHILE TRUE DO\n   x:=1;\n ENDPROC\n"
                           "ENDMODULE\n"),
               std::runtime_error)
      << "an unclosed WHILE";
  EXPECT_THROW(parse_rapid("MODULE M\n PROC main()\n  EGMReset id\n ENDPROC\nENDMODULE\n"),
               std::runtime_error)
      << "a statement without ';'";
  EXPECT_THROW(parse_rapid("MODULE M\n CONST num a:=\"x;\nENDMODULE\n"), std::runtime_error)
      << "an unterminated string";
  EXPECT_NO_THROW(
      parse_rapid("MODULE M\n PROC main()\n  EGMReset id;\n ERROR\n  RAISE;\n"
                  " ENDPROC\nENDMODULE\n"));
  EXPECT_THROW(parse_cfg("COM_TRP:\n -Name \"x\"\n"), std::runtime_error) << "no header";
  EXPECT_THROW(parse_cfg("SIO:CFG_1.0:6:1::\n -Name \"x\"\n"), std::runtime_error)
      << "an instance before a type";
  const CfgFile f = parse_cfg(
      "SIO:CFG_1.0:6:1::\n#\nCOM_TRP:\n\n  -Name \"a b\" -Flag\\\n"
      "  -Port 7 -Neg -1\n\n  -Name \"c\"\n");
  ASSERT_EQ(f.types.at("COM_TRP").size(), 2U);
  EXPECT_EQ(f.types.at("COM_TRP")[0].at("Name"), "a b");
  EXPECT_EQ(f.types.at("COM_TRP")[0].at("Flag"), "");
  EXPECT_EQ(f.types.at("COM_TRP")[0].at("Port"), "7");
  EXPECT_EQ(f.types.at("COM_TRP")[0].at("Neg"), "-1");
}
