// libFuzzer target: the Abaqus reader (see fuzz_reader.h).
#include "fuzz_reader.h"

HC_FUZZ_VOLUME_READER(Abaqus)
