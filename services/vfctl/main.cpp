// vfctl: the operator console. Joins the DDS domain as a plain participant (no
// heartbeat) and talks to the services over their topics; its offline commands run the
// services' code on files. The command line is CLI11's: one file per command group
// (status, echo_pub, path, emg, fixture, session, export; offline.cpp runs the offline
// ones), this file only builds the app, reads the global options and runs the command.
//
//   vfctl [--domain N] [--profiles FILE] [--security-dir DIR [--identity NAME]] COMMAND ...
//                                                         (vfctl --help lists them)
//
// Exit codes: 0 done, 1 the command failed, 2 bad command line, 3 status --expect unmet.
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <iostream>
#include <sstream>

#include "console.hpp"

#ifndef AVF_DEFAULT_QOS_FILES
#define AVF_DEFAULT_QOS_FILES ""
#endif

namespace avf::vfctl {
namespace {

// DDS domain ids that Fast DDS maps to ports (RTPS well-known ports): 0..232.
constexpr long kMaxDomain = 232;

std::optional<int> parse_domain(const std::string& text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 3) {
    return std::nullopt;
  }
  const long v = std::strtol(text.c_str(), nullptr, 10);
  if (v > kMaxDomain) return std::nullopt;
  return static_cast<int>(v);
}

std::filesystem::path default_profiles() {
  if (const char* env = std::getenv("FASTDDS_DEFAULT_PROFILES_FILE"); env && *env) return env;
  std::stringstream ss(AVF_DEFAULT_QOS_FILES);
  std::string candidate;
  while (std::getline(ss, candidate, ':')) {
    if (!candidate.empty() && std::filesystem::exists(candidate)) return candidate;
  }
  return {};
}

// The deepest subcommand given, e.g. "trial start" for an error inside it, so the message
// says which usage to read.
const CLI::App* deepest(const CLI::App& app, std::string& path) {
  path = "vfctl";
  const CLI::App* a = &app;
  for (auto subs = a->get_subcommands(); !subs.empty(); subs = a->get_subcommands()) {
    a = subs.front();
    path += " " + a->get_name();
  }
  return a;
}

void report_parse_error(const CLI::App& app, const CLI::ParseError& e) {
  std::string path;
  const CLI::App* at = deepest(app, path);
  // A group without its subcommand: CLI11 says "A subcommand is required" even when a
  // misspelt one was given (it is left over): name that one instead.
  const auto left = app.remaining(true);  // a word left over falls through to the top
  const bool is_group = !at->get_subcommands([](const CLI::App*) { return true; }).empty();
  if (is_group && at->get_subcommands().empty() && !left.empty() && !left.front().starts_with("-")) {
    std::cerr << path << ": unknown command '" << left.front() << "' (" << path << " --help lists them)\n";
    return;
  }
  std::string what = e.what();
  // CLI11 writes "--task: must be ..."; the message reads "--task must be ...".
  if (e.get_name() == "ValidationError") {
    if (const auto colon = what.find(": "); colon != std::string::npos) what.erase(colon, 1);
  }
  std::cerr << path << ": " << what << " (" << path << " --help)\n";
}

}  // namespace
}  // namespace avf::vfctl

int main(int argc, char** argv) {
  using namespace avf::vfctl;
  CLI::App app("vfctl: the operator console of the adaptive virtual fixture.", "vfctl");
  // A repeated option takes its last value, as vfctl always did.
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.require_subcommand(1);
  // The global options are also accepted after the command (vfctl status --domain 3).
  app.fallthrough();

  std::string domain_text;
  std::string profiles_text;
  app.add_option("--domain", domain_text, "DDS domain id, 0..232")
      ->type_name("N")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            return parse_domain(s) ? "" : "must be an integer in [0, 232] (got '" + s + "')";
          },
          "0..232"));
  app.add_option("--profiles", profiles_text, "Fast DDS QoS profiles (XML)")->type_name("FILE");
  std::string security_dir_text;
  std::string identity = "operator";
  app.add_option("--security-dir", security_dir_text,
                 "join with DDS Security from this lab security directory (docs/security.md)")
      ->type_name("DIR");
  app.add_option("--identity", identity, "the identity in the security directory (default: operator)")
      ->type_name("NAME");
  std::string peers_text, discovery_server;
  app.add_option("--peers", peers_text, "discover these hosts by unicast (comma-separated IPv4), as dds.peers")
      ->type_name("A,B");
  app.add_option("--discovery-server", discovery_server, "use these discovery servers (IP:PORT;...), as dds.discovery_server")
      ->type_name("IP:PORT");

  Command chosen;
  add_status(app, chosen);
  add_echo_pub(app, chosen);
  add_path(app, chosen);
  add_emg(app, chosen);
  add_fixture(app, chosen);
  add_session(app, chosen);
  add_export(app, chosen);
  // Set after the groups, or every subcommand's help would repeat it.
  app.footer(
      "The domain is --domain, else AVF_DOMAIN_ID, else 0. The QoS profiles are --profiles, else\n"
      "FASTDDS_DEFAULT_PROFILES_FILE, else the installed configs/qos/avf_qos.xml. DDS Security is on\n"
      "with --security-dir, else AVF_SECURITY_DIR, as --identity (default: operator).\n"
      "Exit codes: 0 done, 1 the command failed, 2 bad command line, 3 status --expect unmet.\n"
      "vfctl COMMAND --help describes a command's options.");

  if (argc < 2) {
    std::cerr << app.help();
    return kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help
    report_parse_error(app, e);
    return kExitUsage;
  }

  int domain = 0;
  if (!domain_text.empty()) {
    domain = *parse_domain(domain_text);
  } else if (const char* env = std::getenv("AVF_DOMAIN_ID"); env && *env) {
    const auto d = parse_domain(env);
    if (!d) {
      std::cerr << "vfctl: AVF_DOMAIN_ID='" << env << "' is not an integer in [0, 232]\n";
      return kExitUsage;
    }
    domain = *d;
  }
  if (!chosen) {  // every group requires a subcommand, so parsing chose one; defensive
    std::cerr << app.help();
    return kExitUsage;
  }
  avf::dds::SecurityOptions security;
  if (security_dir_text.empty()) {
    if (const char* env = std::getenv("AVF_SECURITY_DIR"); env && *env) security_dir_text = env;
  }
  if (!security_dir_text.empty()) security = {.enabled = true, .dir = security_dir_text, .identity = identity};
  Console console(domain, profiles_text.empty() ? default_profiles() : std::filesystem::path(profiles_text),
                  std::move(security), avf::dds::parse_peers(peers_text), discovery_server);
  try {
    return chosen(console);
  } catch (const std::exception& e) {
    std::cerr << "vfctl: " << e.what() << "\n";
    return kExitFailure;
  }
}
