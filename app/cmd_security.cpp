// `proxbase security init DIR | add NAME --role ROLE | show DIR`: the DDS Security PKI of a
// robot (comms/pki/). The daemon and every tool read it through dds.security in robot.yaml.
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "command_registry.hpp"
#include "proxbase/comms/security.hpp"
#include "proxbase/pki/pki.hpp"

namespace proxbase::app {
namespace {

struct SecurityFlags {
  std::string dir;
  std::string name;
  std::vector<std::string> roles;
  long days = 365;
  long ca_days = 3650;
  std::string not_before;  // YYYY-MM-DD (UTC); "" = now
  std::uint32_t domain_min = 0, domain_max = 230;
};

std::time_t parse_date(const std::string& text) {
  if (text.empty()) return 0;
  struct tm tm {};
  if (strptime(text.c_str(), "%Y-%m-%d", &tm) == nullptr) {
    throw pki::PkiError("--not-before '" + text + "': expected YYYY-MM-DD");
  }
  return timegm(&tm);
}

template <class F>
int guarded(F&& f) {
  try {
    return f();
  } catch (const pki::PkiError& e) {
    std::fprintf(stderr, "security: %s\n", e.what());
    return 2;
  }
}

int run_init(const SecurityFlags& f) {
  return guarded([&] {
    pki::InitOptions o;
    o.ca_days = f.ca_days;
    o.identity = {parse_date(f.not_before), f.days};
    o.domain_min = f.domain_min;
    o.domain_max = f.domain_max;
    pki::init_pki(f.dir, o);
    std::printf("security: PKI made in %s (CA keys in %s/private, keep them off the robot once "
                "provisioned)\n\n%s", f.dir.c_str(), f.dir.c_str(),
                pki::format_pki(pki::inspect_pki(f.dir)).c_str());
    return 0;
  });
}

int run_add(const SecurityFlags& f) {
  return guarded([&] {
    pki::add_identity(f.dir, f.name, f.roles, {parse_date(f.not_before), f.days});
    const std::string problem = comms::check_security({true, f.dir, f.name});
    std::printf("security: participant '%s' added to %s%s%s\n", f.name.c_str(), f.dir.c_str(),
                problem.empty() ? "" : "; NOT USABLE: ", problem.c_str());
    return 0;
  });
}

int run_revoke(const SecurityFlags& f) {
  return guarded([&] {
    pki::revoke_identity(f.dir, f.name);
    std::printf("security: '%s' revoked in %s/identity_ca.crl; restart the daemon and the other "
                "participants so that they load it\n", f.name.c_str(), f.dir.c_str());
    return 0;
  });
}

int run_show(const SecurityFlags& f) {
  return guarded([&] {
    const pki::PkiInfo info = pki::inspect_pki(f.dir);
    std::printf("%s", pki::format_pki(info).c_str());
    bool ok = info.governance_problem.empty();
    for (const auto& id : info.identities) ok = ok && id.problem.empty();
    return ok ? 0 : 1;
  });
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto f = std::make_shared<SecurityFlags>();
  auto* cmd = root.add_subcommand("security", "DDS Security PKI: identities, roles and permissions");
  cmd->require_subcommand(1);
  std::string roles_help;
  for (const auto& r : comms::roles()) {
    roles_help += "\n  " + std::string(r.name) + ": " + std::string(r.purpose);
  }

  auto* init = cmd->add_subcommand("init", "make a PKI: both CAs, the signed governance and one "
                                           "participant per role");
  init->add_option("dir", f->dir, "PKI folder (absent or empty)")->required();
  init->add_option("--days", f->days, "validity of the participants' certificates and grants, days")
      ->capture_default_str();
  init->add_option("--ca-days", f->ca_days, "validity of the two CAs, days")->capture_default_str();
  init->add_option("--domain-min", f->domain_min, "lowest DDS domain covered")->capture_default_str();
  init->add_option("--domain-max", f->domain_max, "highest DDS domain covered")->capture_default_str();
  init->callback([f] { exit_code() = run_init(*f); });

  auto* add = cmd->add_subcommand("add", "add (or replace) one participant with its roles");
  add->add_option("name", f->name, "participant name (certificate CN)")->required();
  add->add_option("--pki", f->dir, "PKI folder")->required();
  add->add_option("--role", f->roles, "role, repeatable or comma-separated:" + roles_help)
      ->required()
      ->delimiter(',');
  add->add_option("--days", f->days, "validity, days")->capture_default_str();
  add->add_option("--not-before", f->not_before, "start of validity, YYYY-MM-DD UTC (default now)");
  add->callback([f] { exit_code() = run_add(*f); });

  auto* revoke = cmd->add_subcommand("revoke", "withdraw a participant (a lost tablet): its "
                                               "certificate goes on the identity CA's revocation list");
  revoke->add_option("name", f->name, "participant name")->required();
  revoke->add_option("--pki", f->dir, "PKI folder")->required();
  revoke->callback([f] { exit_code() = run_revoke(*f); });

  auto* show = cmd->add_subcommand("show", "who may write and read what, and when each "
                                           "certificate expires; exit 1 if any part is unusable");
  show->add_option("dir", f->dir, "PKI folder")->required();
  show->callback([f] { exit_code() = run_show(*f); });
});

}  // namespace
}  // namespace proxbase::app
