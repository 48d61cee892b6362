#pragma once
/// The SQL migrations of schema/, embedded in the library at build time.

#include <string>
#include <vector>

namespace punctual::store_detail {

/// One migration file.
struct Migration {
  int version;       ///< from the file name: 001_init.sql is 1
  const char* name;  ///< file name without extension
  const char* sql;   ///< the file's text
};

/// Every migration, in version order (1, 2, ...).
const std::vector<Migration>& embedded_migrations();

}  // namespace punctual::store_detail
