// libFuzzer target: the Medit reader (see fuzz_reader.h).
#include "fuzz_reader.h"

HC_FUZZ_VOLUME_READER(Medit)
