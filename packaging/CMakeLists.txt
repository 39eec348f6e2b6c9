# packaging: what goes onto the robot computer, and the Debian package that carries it
# (`cpack -G DEB` in the build folder, or scripts/package.sh). One component, `robot`:
#   /usr/bin/proxbased, proxbase, proxbase-companion         the daemon, the tools, the companion
#   /usr/libexec/proxbase/proxbase-can-setup                  the CAN bring-up (ExecStartPre=+)
#   /usr/share/proxbase/models/default.pxbm, data/, web/      the general model, the dialogue, ATL's
#                                                             training domain, the tablet app
#   /etc/proxbase/robot.yaml, cyclonedds.xml, /etc/default/proxbase   conffiles
#   /lib/systemd/system/proxbased.service, proxbase-companion.service
#   /var/lib/proxbase (made by postinst, owned by the proxbase system user)
# Not in it: proxbase-lab (training), proxbase-sim and the HIL simulator, tests, benchmarks.
include(GNUInstallDirs)

set(PROXBASE_SYSTEMD_UNIT_DIR "/lib/systemd/system" CACHE PATH
    "where the systemd units are installed (absolute: Debian 12 keeps them in /lib)")

install(TARGETS proxbased proxbase proxbase-companion RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        COMPONENT robot)
install(PROGRAMS proxbase-can-setup DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/proxbase COMPONENT robot)
install(FILES ${CMAKE_SOURCE_DIR}/models/default.pxbm
        DESTINATION ${CMAKE_INSTALL_DATADIR}/proxbase/models COMPONENT robot)
install(FILES ${CMAKE_SOURCE_DIR}/data/questions.json ${CMAKE_SOURCE_DIR}/data/atl_training_domain.csv
        DESTINATION ${CMAKE_INSTALL_DATADIR}/proxbase/data COMPONENT robot)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/companion/web/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/proxbase/web COMPONENT robot)

# The robot's robot.yaml is config/robot.yaml with the robot's paths and bus: derived here, so the
# defaults and comments stay stated once. Each replacement must hit, or configuring fails.
file(READ ${CMAKE_SOURCE_DIR}/config/robot.yaml robot_yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/config/robot.yaml)
function(proxbase_robot_yaml_replace from to)
  string(FIND "${robot_yaml}" "${from}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "packaging: config/robot.yaml no longer contains '${from}'; update packaging/CMakeLists.txt")
  endif()
  string(REPLACE "${from}" "${to}" replaced "${robot_yaml}")
  set(robot_yaml "${replaced}" PARENT_SCOPE)
endfunction()
proxbase_robot_yaml_replace(
  "interface: vcan0          # the HIL rig's bus; the robot package's config names can0"
  "interface: can0           # the robot's drive bus (bring-up: proxbase-can-setup)")
proxbase_robot_yaml_replace(
  "path: ../models/default.pxbm   # the general model; relative to this file"
  "path: /usr/share/proxbase/models/default.pxbm   # the general model")
proxbase_robot_yaml_replace(
  "people_dir: \"\"            # per-person models <dir>/<person_id>/model.pxbm; \"\" = general model for all"
  "people_dir: /var/lib/proxbase/people   # <dir>/<person_id>/model.pxbm, written by personalising")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/etc/robot.yaml "${robot_yaml}")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/etc/robot.yaml config/cyclonedds.xml
        DESTINATION /etc/proxbase COMPONENT robot)
install(FILES config/proxbase.default DESTINATION /etc/default RENAME proxbase COMPONENT robot)
install(FILES systemd/proxbased.service systemd/proxbase-companion.service
        DESTINATION ${PROXBASE_SYSTEMD_UNIT_DIR} COMPONENT robot)

# Debian's documentation files: the copyright (with SocNav1's attribution) and a changelog,
# compressed as Debian policy wants (gzip -9n: no name or time stamp in the header).
configure_file(debian/changelog ${CMAKE_CURRENT_BINARY_DIR}/doc/changelog @ONLY)
find_program(PROXBASE_GZIP gzip REQUIRED)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/doc/changelog.gz
  COMMAND ${PROXBASE_GZIP} -9nkf ${CMAKE_CURRENT_BINARY_DIR}/doc/changelog
  DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/doc/changelog)
add_custom_target(proxbase_package_docs ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/doc/changelog.gz)
install(FILES debian/copyright ${CMAKE_CURRENT_BINARY_DIR}/doc/changelog.gz README.Debian
        DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/proxbase COMPONENT robot)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME proxbase)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "proxbase developers <proxbase@example.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "person-aware approach controller for a CiA 402 differential-drive home robot")
# The extended description (CPack indents it; the synopsis is the summary above).
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "proxbase drives a small differential-drive base (two CiA 402 wheel drives on
SocketCAN) toward a person and stops at the distance that person finds
comfortable, predicted by a proxemics network and learnt from the stops they
make. The package holds the robot daemon (proxbased: real-time loop, DDS with
DDS Security), the operator tools (proxbase) and the tablet companion
(proxbase-companion), with their systemd units and the CAN bring-up.")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL robot)
set(CPACK_DEBIAN_ENABLE_COMPONENT_DEPENDS OFF)
set(CPACK_DEBIAN_ROBOT_PACKAGE_NAME proxbase)
set(CPACK_DEBIAN_ROBOT_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Beside the shared libraries dpkg-shlibdeps finds (libddsc0debian among them, which also ships
# Cyclone's security plugins the participants load at run time): the postinst's user and the
# bring-up's `ip`.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, iproute2")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm ${CMAKE_CURRENT_SOURCE_DIR}/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_STRIP_FILES TRUE)
# The arm64 cross build (cmake/toolchains/aarch64-linux-gnu.cmake, build-arm64/) makes
# proxbase_<version>_arm64.deb: dpkg-shlibdeps then reads the aarch64 binaries with
# aarch64-linux-gnu-objdump and the :arm64 libraries' shlibs, which it does for DEB_HOST_ARCH
# (set in cpack's environment by the project config file).
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/cpack_arm64.cmake "set(ENV{DEB_HOST_ARCH} arm64)\n")
  set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_CURRENT_BINARY_DIR}/cpack_arm64.cmake)
endif()
include(CPack)
