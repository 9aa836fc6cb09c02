#pragma once
// CLI11's application class, declared: a header that only registers commands on a
// CLI::App& needs no more, and CLI11's own header (the heaviest in the build, 5-12 s a
// translation unit) stays in the .cpp files that define the commands.
namespace CLI {
class App;
}  // namespace CLI
