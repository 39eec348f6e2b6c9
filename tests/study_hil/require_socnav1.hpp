// The study and ATL sessions read SocNav1's dev scenarios; without the data set these HIL tests
// skip, saying where they looked (the data is never committed).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>

#include "proxbase/learn/socnav1.hpp"

#define PROXBASE_REQUIRE_SOCNAV1()                                                             \
  if (!std::filesystem::is_directory(proxbase::learn::resolve_socnav1_dir() /      \
                                     "raw_data")) {                                            \
    GTEST_SKIP() << "SocNav1 not found at "                                                    \
                 << proxbase::learn::resolve_socnav1_dir()                          \
                 << " (set SOCNAV1_DIR to run the study and ATL tests)";                       \
  }
