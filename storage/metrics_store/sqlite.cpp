#include "storage/metrics_store/sqlite.hpp"

#include <cmath>
#include <exception>
#include <limits>

namespace dancerl::metrics_store::sql {

Result<std::unique_ptr<Connection>> Connection::open(const std::string& path, bool read_only,
                                                     int busy_timeout_ms) {
  sqlite3* db = nullptr;
  const int flags = read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  const int code = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  if (code != SQLITE_OK) {
    std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(code);
    sqlite3_close_v2(db);
    if (read_only) message += " (does the file exist?)";
    return fail_file(path, "cannot open the metrics database: " + message);
  }
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, busy_timeout_ms);
  return std::unique_ptr<Connection>(new Connection(db, path, busy_timeout_ms));
}

Connection::~Connection() {
  statements_.clear();  // finalize every statement before closing
  sqlite3_close_v2(db_);
}

Error Connection::error(std::string_view what, int code) const {
  std::string message = path_ + ": " + std::string(what) + ": " + sqlite3_errmsg(db_);
  last_failure_ = code & 0xff;
  switch (code & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      message += " (another process held the database for more than " +
                 std::to_string(busy_timeout_ms_) + " ms; retry, or raise the busy timeout)";
      break;
    case SQLITE_NOTADB:
      message += " (this is not a SQLite file: not a dancerl metrics database)";
      break;
    case SQLITE_CORRUPT:
      message += " (the file is damaged: restore it or start a new database)";
      break;
    case SQLITE_READONLY:
      message += " (opened read-only, or the file or its folder is not writable)";
      break;
    case SQLITE_FULL:
      message += " (the disk holding it is full)";
      break;
    default:
      break;
  }
  return Error{std::move(message)};
}

Status Connection::exec(const char* sql, std::string_view what) {
  const int code = sqlite3_exec(db_, sql, nullptr, nullptr, nullptr);
  if (code != SQLITE_OK) return std::unexpected(error(what, code));
  return {};
}

Result<sqlite3_stmt*> Connection::prepare(const std::string& sql, std::string_view what) {
  if (const auto found = statements_.find(sql); found != statements_.end()) {
    sqlite3_reset(found->second.get());
    sqlite3_clear_bindings(found->second.get());
    return found->second.get();
  }
  sqlite3_stmt* statement = nullptr;
  const int code = sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size()),
                                      SQLITE_PREPARE_PERSISTENT, &statement, nullptr);
  if (code != SQLITE_OK) {
    sqlite3_finalize(statement);
    return std::unexpected(error(what, code));
  }
  statements_.emplace(sql, StatementPtr(statement));
  return statement;
}

Status Connection::transaction(const std::function<Status()>& body, std::string_view what) {
  return run_transaction(false, body, what);
}

Status Connection::read_transaction(const std::function<Status()>& body, std::string_view what) {
  return run_transaction(true, body, what);
}

Status Connection::run_transaction(bool read, const std::function<Status()>& body,
                                   std::string_view what) {
  auto run_body = [&]() -> Status {
    ++transaction_depth_;
    Status result;
    try {
      result = body();
    } catch (const std::exception& e) {
      result = fail_file(path_, std::string(what) + ": unexpected failure: " + e.what());
    }
    --transaction_depth_;
    return result;
  };
  if (transaction_depth_ > 0) {  // part of the transaction already open
    // A write joining a read transaction would take the lock only at its first write, fail
    // at once if another process committed since the reads began, and commit with the reads.
    if (reading_ && !read)
      return fail_file(path_, std::string(what) + ": a write inside a read transaction");
    return run_body();
  }
  last_failure_ = SQLITE_OK;
  if (auto begun = exec(read ? "BEGIN" : "BEGIN IMMEDIATE", what); !begun) return begun;
  reading_ = read;
  Status result = run_body();
  if (result) {
    const int code = sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
    if (code == SQLITE_OK) return {};
    result = std::unexpected(error(what, code));
  }
  // Nothing of a failed transaction stays; ROLLBACK fails only when SQLite already undid it.
  sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  return result;
}

void Query::check_bind(int code) {
  if (code != SQLITE_OK && bind_error_ == SQLITE_OK) bind_error_ = code;
  ++next_;
}

Query& Query::arg(std::string_view text) {
  check_bind(sqlite3_bind_text(statement_, next_, text.data(), static_cast<int>(text.size()),
                               SQLITE_TRANSIENT));
  return *this;
}

Query& Query::arg(int64_t value) {
  check_bind(sqlite3_bind_int64(statement_, next_, value));
  return *this;
}

Query& Query::arg(double value) {
  check_bind(std::isnan(value) ? sqlite3_bind_null(statement_, next_)
                               : sqlite3_bind_double(statement_, next_, value));
  return *this;
}

Result<bool> Query::step() {
  if (bind_error_ != SQLITE_OK) return std::unexpected(connection_.error(what_, bind_error_));
  const int code = sqlite3_step(statement_);
  if (code == SQLITE_ROW) return true;
  if (code == SQLITE_DONE) return false;
  return std::unexpected(connection_.error(what_, code));
}

Status Query::run() {
  while (true) {
    const auto row = step();
    if (!row) return std::unexpected(row.error());
    if (!*row) return {};
  }
}

double Query::real(int column) const {
  if (is_null(column)) return std::numeric_limits<double>::quiet_NaN();
  return sqlite3_column_double(statement_, column);
}

std::string Query::text(int column) const {
  const auto* bytes = sqlite3_column_text(statement_, column);
  if (!bytes) return {};
  return std::string(reinterpret_cast<const char*>(bytes),
                     static_cast<size_t>(sqlite3_column_bytes(statement_, column)));
}

}  // namespace dancerl::metrics_store::sql
