#pragma once
/// Server-Sent Events framing (WHATWG HTML, "Server-sent events"): the bytes of one event,
/// a comment that keeps an idle connection open, and the Last-Event-ID a browser sends back
/// when it reconnects.

#include <cstdint>
#include <optional>
#include <string>

namespace punctual::dashboard {

/// "id: <id>\nevent: <type>\ndata: <line>\n...\n\n": one `data:` line per line of `data`
/// (a CR, LF or CRLF ends a line), so the browser gets `data` back joined with LF.
std::string sse_event(std::uint64_t id, const std::string& type, const std::string& data);

/// ": <text>\n\n", ignored by browsers; `text` is cut at its first line break.
std::string sse_comment(const std::string& text);

/// "retry: <ms>\n\n": how long a browser waits before it reconnects, milliseconds.
std::string sse_retry(unsigned milliseconds);

/// The sequence number in a Last-Event-ID header: decimal digits only (surrounding spaces
/// allowed), at most 2^64 - 1; nullopt for anything else (an empty or foreign id), which
/// the stream answers with a snapshot.
std::optional<std::uint64_t> parse_last_event_id(const std::string& header);

}  // namespace punctual::dashboard
