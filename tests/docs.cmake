# SPDX-License-Identifier: MIT
# The manual page and the bash completion against the program's own options
# (tests/support/cli_docs_check.cmake), and `cmake --install` putting the program, the page and
# the completion where Debian expects them (tests/support/install_check.cmake).
add_test(NAME cli_docs
         COMMAND ${CMAKE_COMMAND} -DGBGI=$<TARGET_FILE:gbgi> -DSRC=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/support/cli_docs_check.cmake)
add_test(NAME install_layout
         COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-check
                 -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/support/install_check.cmake)
set_tests_properties(cli_docs install_layout PROPERTIES LABELS cpu TIMEOUT 60)
