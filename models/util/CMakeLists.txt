# models/util: the floor under every non-synthesizable library of ptp — ptp::Error
# (error.hpp), output files that appear whole or not at all (atomic_file.hpp), process and thread
# CPU seconds (cpu_time.hpp), and ptp::sc_run (sc_run.hpp, header-only, for the SystemC users).
# It depends on nothing of ptp, so models/, host/, tb/ and tests/ all include it downwards
# (README "Layering"). hw/ does not use it: hw/ is synthesizable and neither throws nor writes
# files.
add_library(ptp_util STATIC atomic_file.cpp)
target_include_directories(ptp_util PUBLIC ${PTP_INCLUDE_INTERFACE})
