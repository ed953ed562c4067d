// The test's check that a message names what it must: EXPECT_CONTAINS(text, part).
#pragma once
#include <gtest/gtest.h>

#include <string>

#define EXPECT_CONTAINS(haystack, needle)                                                                 \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "expected '" << (needle) << "' in: '" \
                                                                   << (haystack) << "'"
