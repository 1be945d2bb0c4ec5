// libFuzzer target: the Vtu reader (see fuzz_reader.h).
#include "fuzz_reader.h"

HC_FUZZ_VOLUME_READER(Vtu)
