#pragma once
/// Text from the wire or from the store made safe to print: whatever it holds, it prints as
/// one line with no control character, so that a task id can neither forge a log entry,
/// split a line nor send escape sequences to an operator's terminal.

#include <string>
#include <string_view>

namespace punctual {

/// `text` with every byte that could change how a line reads escaped: `\` as `\\`, `"` as
/// `\"`, newline, carriage return and tab as `\n`, `\r`, `\t`, every other control
/// character (C0, DEL, and the C1 range U+0080..U+009F), the Unicode line and paragraph
/// separators and the bidirectional overrides as `\xNN` per byte, and every byte that is not
/// part of well-formed UTF-8 as `\xNN`. Well-formed printable UTF-8 is kept as is.
std::string printable(std::string_view text);

}  // namespace punctual
