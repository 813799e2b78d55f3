# models/cost: operation counts of the proposed pipeline and of a classic BVH ray caster
# (paper Table 3, eq. 21, Fig. 2; docs/opcount.md)
add_library(ptp_cost STATIC opcost.cpp classic.cpp measure.cpp)
target_include_directories(ptp_cost PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ptp_cost PUBLIC ptp_host ptp_datapath glm::glm Threads::Threads)
