// squish_shim.cpp: the only C++ in compression; no exception crosses into C.
#include "squish_shim.h"

#include <squish.h>

extern "C" int radm_squish_bc1_block(const uint8_t rgba[64], uint8_t block[8])
{
    try {
        squish::Compress(rgba, block, squish::kDxt1 | squish::kColourIterativeClusterFit);
        return 0;
    } catch (...) {
        return -1;
    }
}
