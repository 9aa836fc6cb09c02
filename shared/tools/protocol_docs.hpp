#pragma once
// Host-only: derives the DBC file and the protocol document's message tables from the
// message table (granular/protocol/descriptors.hpp). Used by granular_protocol_gen (the
// `dbc` build target) and by the test that the committed files agree with the table.
#include <cstdint>
#include <string>

#include "granular/protocol/constants.hpp"

namespace granular::protocol::docs {

/// The DBC text (Vector CANdb++ format) of every message, with the identifiers of board
/// `node_id` (0..kMaxNodeId; other boards' ids are id + (their node id - node_id)).
/// Deterministic: the same table gives byte-identical text.
[[nodiscard]] std::string generate_dbc(std::uint8_t node_id = kDefaultNodeId);

/// Markdown: an overview table of all messages and one section per message with its
/// signals (bit position, width, signedness, raw range, scaling, unit, meaning, values).
[[nodiscard]] std::string generate_message_tables();

inline constexpr const char* kBeginMarker =
    "<!-- BEGIN GENERATED MESSAGE TABLES (make target dbc) -->";
inline constexpr const char* kEndMarker = "<!-- END GENERATED MESSAGE TABLES -->";

/// Returns `document` with the text between kBeginMarker and kEndMarker replaced by
/// `tables`. Throws std::invalid_argument if a marker is missing or out of order.
[[nodiscard]] std::string splice_generated(const std::string& document, const std::string& tables);

}  // namespace granular::protocol::docs
