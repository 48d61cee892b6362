#pragma once
/// Text from the wire or from the store made safe to print: whatever it holds, it prints as
/// one line with no control character, so that a task id can neither forge a log entry,
/// split a line nor send escape sequences to an operator's terminal.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace punctual {

/// `text` with every byte that could change how a line reads escaped: `\` as `\\`, `"` as
/// `\"`, newline, carriage return and tab as `\n`, `\r`, `\t`, every other control
/// character (C0, DEL, and the C1 range U+0080..U+009F), the Unicode line and paragraph
/// separators and the bidirectional overrides as `\xNN` per byte, and every byte that is not
/// part of well-formed UTF-8 as `\xNN`. Well-formed printable UTF-8 is kept as is.
std::string printable(std::string_view text);

/// Length (2-4) of the well-formed UTF-8 sequence of a non-ASCII character starting at
/// text[i] (RFC 3629: no overlong forms, no surrogates, nothing past U+10FFFF), with its
/// code point in `code_point`; 0 when it is not one.
std::size_t utf8_sequence(std::string_view text, std::size_t i, std::uint32_t& code_point);

}  // namespace punctual
