# The installable CMake package (docs/package.md): headers under include/ptp with the paths they
# have in this repository, the static libraries, and lib/cmake/ptp/ptpConfig.cmake, which finds the
# dependencies again for the user (SystemC through pkg-config, as this build does) and imports
# the targets as ptp::NAME. export() writes the same targets for use from this build tree.
include(CMakePackageConfigHelpers)

set(PTP_PACKAGE_TARGETS ptp_systemc ptp_util ptp_datapath ptp_hw_modules ptp_models ptp_bus ptp_cycle ptp_host)
if(TARGET ptp_ip)
  list(APPEND PTP_PACKAGE_TARGETS ptp_ip ptp_rtl)
endif()
set_target_properties(ptp_systemc PROPERTIES EXPORT_NAME systemc)
set_target_properties(ptp_util PROPERTIES EXPORT_NAME util)
set_target_properties(ptp_datapath PROPERTIES EXPORT_NAME datapath)
set_target_properties(ptp_hw_modules PROPERTIES EXPORT_NAME hw)
set_target_properties(ptp_models PROPERTIES EXPORT_NAME models)
set_target_properties(ptp_bus PROPERTIES EXPORT_NAME bus)
set_target_properties(ptp_cycle PROPERTIES EXPORT_NAME cycle)
set_target_properties(ptp_host PROPERTIES EXPORT_NAME host)
if(TARGET ptp_ip)
  set_target_properties(ptp_ip PROPERTIES EXPORT_NAME ip)
  set_target_properties(ptp_rtl PROPERTIES EXPORT_NAME rtl)
endif()
# In-tree users may spell them as the package does.
foreach(t IN LISTS PTP_PACKAGE_TARGETS)
  get_target_property(n ${t} EXPORT_NAME)
  add_library(ptp::${n} ALIAS ${t})
endforeach()

install(TARGETS ${PTP_PACKAGE_TARGETS} EXPORT ptpTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})  # (the include directory comes with each target)
# The public headers: everything the exported libraries' headers include, and nothing of the
# testbenches (tb/) or of the tools that are not exported (models/cost, models/exact).
foreach(dir hw/datapath hw/modules host models/bus models/cycle models/fast models/fb models/reference models/util
            models/ip)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${PTP_INSTALL_INCLUDEDIR}/${dir}
            FILES_MATCHING PATTERN "*.hpp")
  endif()
endforeach()

set(PTP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ptp)
install(EXPORT ptpTargets NAMESPACE ptp:: DESTINATION ${PTP_CMAKE_DIR} FILE ptpTargets.cmake)
export(EXPORT ptpTargets NAMESPACE ptp:: FILE ${PROJECT_BINARY_DIR}/ptpTargets.cmake)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/ptpConfig.cmake.in ${PROJECT_BINARY_DIR}/ptpConfig.cmake
                              INSTALL_DESTINATION ${PTP_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ptpConfigVersion.cmake VERSION ${PROJECT_VERSION}
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ptpConfig.cmake ${PROJECT_BINARY_DIR}/ptpConfigVersion.cmake
        DESTINATION ${PTP_CMAKE_DIR})
