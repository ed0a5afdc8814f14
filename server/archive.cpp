#include "server/archive.hpp"

#include <archive.h>
#include <archive_entry.h>

#include <ctime>
#include <memory>

namespace usv::server {
namespace {

la_ssize_t append(struct archive*, void* out, const void* buffer, size_t length) {
  static_cast<std::string*>(out)->append(static_cast<const char*>(buffer), length);
  return static_cast<la_ssize_t>(length);
}

}  // namespace

std::string zip_of(const std::vector<ArchiveFile>& files, std::string& error) {
  std::string out;
  const std::unique_ptr<struct archive, int (*)(struct archive*)> a(archive_write_new(), archive_write_free);
  const std::unique_ptr<struct archive_entry, void (*)(struct archive_entry*)> entry(archive_entry_new(), archive_entry_free);
  if (!a || !entry) {
    error = "out of memory";
    return "";
  }
  auto failed = [&] {
    error = archive_error_string(a.get()) != nullptr ? archive_error_string(a.get()) : "the archive could not be made";
    return std::string();
  };
  if (archive_write_set_format_zip(a.get()) != ARCHIVE_OK) return failed();
  if (archive_write_open2(a.get(), &out, nullptr, append, nullptr, nullptr) != ARCHIVE_OK) return failed();
  const std::time_t now = std::time(nullptr);
  for (const ArchiveFile& f : files) {
    archive_entry_clear(entry.get());
    archive_entry_set_pathname(entry.get(), f.name.c_str());
    archive_entry_set_size(entry.get(), static_cast<la_int64_t>(f.content.size()));
    archive_entry_set_filetype(entry.get(), AE_IFREG);
    archive_entry_set_perm(entry.get(), 0644);
    archive_entry_set_mtime(entry.get(), now, 0);
    if (archive_write_header(a.get(), entry.get()) != ARCHIVE_OK) return failed();
    if (archive_write_data(a.get(), f.content.data(), f.content.size()) != static_cast<la_ssize_t>(f.content.size())) {
      return failed();
    }
  }
  if (archive_write_close(a.get()) != ARCHIVE_OK) return failed();
  return out;
}

}  // namespace usv::server
