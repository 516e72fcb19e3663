#include "dlsm/core/log.hpp"

#include <cstdio>
#include <mutex>

namespace dlsm::log {
namespace {
std::mutex g_mutex;
Level g_level = Level::info;
Sink g_sink;  // empty: default stderr sink

void default_sink(Level lvl, std::string_view msg) {
  const char* prefix = lvl == Level::warn ? "warning: " : lvl == Level::error ? "error: " : "";
  std::fprintf(stderr, "%s%.*s\n", prefix, static_cast<int>(msg.size()), msg.data());
}
}  // namespace

void set_sink(Sink sink) {
  std::lock_guard lock(g_mutex);
  g_sink = std::move(sink);
}
void set_level(Level lvl) {
  g_level = lvl;
}
Level level() {
  return g_level;
}

void write(Level lvl, std::string_view message) {
  if (lvl < g_level) return;
  std::lock_guard lock(g_mutex);
  if (g_sink)
    g_sink(lvl, message);
  else
    default_sink(lvl, message);
}

}  // namespace dlsm::log
