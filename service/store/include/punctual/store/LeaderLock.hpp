#pragma once
/// Leadership among service instances that serve the same environments over one
/// PostgreSQL (a hot standby): a session advisory lock per environment
/// (pg_try_advisory_lock), held on a connection of its own, so that the server releases it
/// the moment the holder's connection ends (its process killed; a host that vanishes once
/// TCP gives up on it). No consensus of our own: PostgreSQL decides who holds the lock.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <punctual/store/PgHistoryStore.hpp>

namespace punctual {

/// What LeaderLock::check() found.
enum class Leadership : std::uint8_t {
  Held = 0,     ///< every lock is held on a live connection
  Unknown = 1,  ///< the server cannot be reached (no other instance can take the locks either)
  Lost = 2,     ///< the connection was new and another instance holds a lock now
};

/// "held" / "unknown" / "lost".
const char* to_string(Leadership leadership);

/// The advisory-lock key of an environment: FNV-1a (64 bits) of "punctual-leader:" and its
/// id, as a signed bigint. Instances of different environments never share a key.
std::int64_t leader_lock_key(const std::string& environment);

/// The locks of a set of environments. Not thread-safe (one thread checks it).
class LeaderLock {
 public:
  /// Does not connect yet. @param environments ids (an empty list locks the key of "*")
  LeaderLock(PgStoreConfig config, std::vector<std::string> environments);
  ~LeaderLock();
  LeaderLock(const LeaderLock&) = delete;
  LeaderLock& operator=(const LeaderLock&) = delete;

  /// Connects when needed and tries to take every lock, all or none; true when all are held
  /// now. Never throws: a failure is false, with the reason in last_error().
  bool try_acquire();
  /// For the holder: Held while its connection answers; when the connection broke, it is
  /// made again and the locks taken again (Held), or found taken by another (Lost), or the
  /// server is unreachable (Unknown).
  Leadership check();
  /// Releases the locks and closes the connection.
  void release();
  /// True after a successful try_acquire() (until release() or a Lost check).
  bool held() const { return held_; }
  /// The DDS ownership strength of this leader: the next value of the database's sequence
  /// punctual_leader_strength at the acquisition, so that a later leader is always stronger
  /// than an earlier one (also one restarted within the same second).
  std::int32_t strength() const { return strength_; }
  /// Why the last attempt failed (empty after a success).
  const std::string& last_error() const { return last_error_; }
  /// Successful acquisitions so far (the first, and each after a broken connection).
  std::uint64_t acquisitions() const { return acquisitions_; }
  /// The keys, one per environment, in the order they are taken.
  const std::vector<std::int64_t>& keys() const { return keys_; }

 private:
  struct Connection;
  bool take_all();
  PgStoreConfig config_;
  std::vector<std::int64_t> keys_;
  std::unique_ptr<Connection> connection_;
  bool held_ = false;
  std::int32_t strength_ = 0;
  std::uint64_t acquisitions_ = 0;
  std::string last_error_;
};

}  // namespace punctual
