// `proxbase security` provisioning (OpenSSL, no DDS): what the documents grant, what refuses.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "proxbase/comms/security.hpp"
#include "proxbase/comms/types.hpp"
#include "proxbase/pki/pki.hpp"

namespace {

namespace fs = std::filesystem;
using namespace proxbase;

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("pki_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

std::set<std::string> as_set(std::span<const char* const> topics) {
  return {topics.begin(), topics.end()};
}

TEST(Pki, init_makes_one_usable_identity_per_robot_role_whose_signed_grant_is_the_role_table) {
  const fs::path dir = fresh_dir("init");
  pki::init_pki(dir.string());
  const pki::PkiInfo info = pki::inspect_pki(dir.string());
  EXPECT_EQ(info.governance_problem, "");
  ASSERT_EQ(info.identities.size(), 4u);
  for (const auto& id : info.identities) {
    EXPECT_EQ(id.problem, "") << id.name;
    ASSERT_EQ(id.roles.size(), 1u) << id.name;
    EXPECT_EQ(id.roles[0], id.name);
    const comms::Role* role = comms::find_role(id.name);
    ASSERT_NE(role, nullptr);
    EXPECT_EQ(std::set<std::string>(id.publish.begin(), id.publish.end()), as_set(role->publish)) << id.name;
    EXPECT_EQ(std::set<std::string>(id.subscribe.begin(), id.subscribe.end()), as_set(role->subscribe)) << id.name;
    EXPECT_EQ(id.subject, "CN=" + id.name + ",O=proxbase");
  }
  // Private keys are readable by their owner only.
  EXPECT_EQ(fs::status(dir / "identities/daemon/key.pem").permissions() & fs::perms::group_read, fs::perms::none);
  EXPECT_EQ(fs::status(dir / "private").permissions() & fs::perms::others_read, fs::perms::none);
  fs::remove_all(dir);
}

TEST(Pki, the_observer_may_write_nothing_and_the_tracker_only_poses_and_the_room) {
  EXPECT_TRUE(comms::find_role("observer")->publish.empty());
  EXPECT_EQ(as_set(comms::find_role("tracker")->publish),
            (std::set<std::string>{comms::topic::kPersonPose, comms::topic::kRoom}));
  for (const char* command : {comms::topic::kStop, comms::topic::kReset, comms::topic::kApproachCommand}) {
    EXPECT_EQ(as_set(comms::find_role("tracker")->publish).count(command), 0u);
    EXPECT_EQ(as_set(comms::find_role("daemon")->publish).count(command), 0u);
  }
}

TEST(Pki, the_governance_encrypts_a_persons_data_and_signs_the_rest_and_refuses_the_unauthenticated) {
  const std::string g = pki::governance_xml(0, 230);
  EXPECT_NE(g.find("<allow_unauthenticated_participants>false<"), std::string::npos);
  EXPECT_NE(g.find("<enable_join_access_control>true<"), std::string::npos);
  EXPECT_NE(g.find("<discovery_protection_kind>ENCRYPT<"), std::string::npos);
  const auto data_kind = [&](const char* topic) {
    const auto at = g.find(std::string("<topic_expression>") + topic + "</topic_expression>");
    const auto kind = g.find("<data_protection_kind>", at);
    return g.substr(kind + 22, g.find('<', kind + 22) - kind - 22);
  };
  for (const char* t : comms::encrypted_topics()) EXPECT_EQ(data_kind(t), "ENCRYPT") << t;
  EXPECT_EQ(data_kind(comms::topic::kStop), "NONE");  // signed: metadata_protection_kind SIGN
  EXPECT_NE(g.find("<topic_expression>*</topic_expression>"), std::string::npos);
}

TEST(Pki, add_combines_roles_and_refuses_an_unknown_role_or_a_bad_name) {
  const fs::path dir = fresh_dir("add");
  pki::InitOptions bare;
  bare.default_identities = false;
  pki::init_pki(dir.string(), bare);
  pki::add_identity(dir.string(), "rig", {"companion", "tracker"});
  const auto info = pki::inspect_pki(dir.string());
  ASSERT_EQ(info.identities.size(), 1u);
  EXPECT_EQ(info.identities[0].roles, (std::vector<std::string>{"companion", "tracker"}));
  EXPECT_EQ(comms::check_security({true, dir.string(), "rig"}), "");
  try {
    pki::add_identity(dir.string(), "x", {"admin"});
    ADD_FAILURE() << "an unknown role was accepted";
  } catch (const pki::PkiError& e) {
    EXPECT_NE(std::string(e.what()).find("role 'admin': unknown"), std::string::npos) << e.what();
  }
  EXPECT_THROW(pki::add_identity(dir.string(), "../etc", {"observer"}), pki::PkiError);
  EXPECT_THROW(pki::init_pki(dir.string()), pki::PkiError);  // not empty: a PKI is made once
  fs::remove_all(dir);
}

TEST(Pki, a_private_key_other_users_can_read_is_refused_naming_the_file) {
  const fs::path dir = fresh_dir("perm");
  pki::init_pki(dir.string());
  const fs::path key = dir / "identities/companion/key.pem";
  fs::permissions(key, fs::perms::others_read, fs::perm_options::add);
  const std::string err = comms::check_security({true, dir.string(), "companion"});
  EXPECT_NE(err.find(key.string()), std::string::npos) << err;
  EXPECT_NE(err.find("other users"), std::string::npos) << err;
  fs::remove_all(dir);
}

TEST(Pki, a_revoked_identity_is_refused_and_the_others_stay_usable) {
  const fs::path dir = fresh_dir("revoke");
  pki::init_pki(dir.string());
  pki::revoke_identity(dir.string(), "companion");
  pki::revoke_identity(dir.string(), "companion");  // idempotent
  pki::revoke_identity(dir.string(), "observer");   // the list keeps earlier entries
  for (const char* name : {"companion", "observer"}) {
    const std::string err = comms::check_security({true, dir.string(), name});
    EXPECT_NE(err.find("revoked on"), std::string::npos) << name << ": " << err;
    EXPECT_NE(err.find("cert.pem"), std::string::npos) << err;
  }
  EXPECT_EQ(comms::check_security({true, dir.string(), "daemon"}), "");
  EXPECT_EQ(comms::security_files(dir.string(), "daemon").crl, (dir / "identity_ca.crl").string());
  EXPECT_THROW(pki::revoke_identity(dir.string(), "nobody"), pki::PkiError);
  fs::remove_all(dir);
}

TEST(Pki, a_revocation_list_not_signed_by_the_identity_ca_is_refused_naming_it) {
  const fs::path a = fresh_dir("crl_a"), b = fresh_dir("crl_b");
  pki::init_pki(a.string());
  pki::init_pki(b.string());
  pki::revoke_identity(b.string(), "tracker");
  fs::copy_file(b / "identity_ca.crl", a / "identity_ca.crl");
  const std::string err = comms::check_security({true, a.string(), "daemon"});
  EXPECT_NE(err.find((a / "identity_ca.crl").string()), std::string::npos) << err;
  EXPECT_NE(err.find("not signed by the identity CA"), std::string::npos) << err;
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Pki, an_identity_of_another_pki_is_not_issued_by_this_identity_ca) {
  const fs::path a = fresh_dir("a"), b = fresh_dir("b");
  pki::init_pki(a.string());
  pki::init_pki(b.string());
  fs::copy_file(b / "identities/daemon/cert.pem", a / "identities/daemon/cert.pem",
                fs::copy_options::overwrite_existing);
  const std::string err = comms::check_security({true, a.string(), "daemon"});
  EXPECT_NE(err.find((a / "identities/daemon/cert.pem").string()), std::string::npos) << err;
  EXPECT_NE(err.find("not issued by the identity CA"), std::string::npos) << err;
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
