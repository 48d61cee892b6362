# What `cmake --install` puts beside the executables: the service configuration and the QoS
# profiles (operator-editable, under etc/punctual), the DDS Security PKI script, the Cyclone
# DDS configuration for readers on another vendor (idl/README.md), and a
# systemd unit whose paths are those of the install prefix (written at install time, so
# `cmake --install build --prefix DIR` gets DIR's paths).
install(FILES service.yaml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/punctual)
install(FILES qos/punctual_profiles.xml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/punctual/qos)
install(PROGRAMS security/make-pki.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/punctual/security)
install(FILES security/README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/punctual/security)
install(FILES interop/cyclonedds.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/punctual/interop)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(CODE "
  set(PUNCTUAL_BIN_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}\")
  set(PUNCTUAL_CONF_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}/punctual\")
  set(PUNCTUAL_DOC_DIR \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}\")
  configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/punctual-service.service.in\"
    \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/punctual-service.service\" @ONLY)
  message(STATUS \"Installing: \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/punctual-service.service\")
  foreach(unit punctual-service@.service punctual-discovery@.service)
    configure_file(\"${CMAKE_CURRENT_SOURCE_DIR}/systemd/\${unit}.in\"
      \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/\${unit}\" @ONLY)
    message(STATUS \"Installing: \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system/\${unit}\")
  endforeach()
")
