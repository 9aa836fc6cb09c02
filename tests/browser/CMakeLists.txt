# The operator page in a real browser (label `browser`): Debian's chromium, headless, driven
# by playwright-core from npm (package.json and package-lock.json here; `npm ci` installs it
# into the build tree as this test's fixture), against a real `granular serve` on the
# simulated cell with a rack. Screenshots: build/host/tests/browser/out/*.png.
find_program(GRANULAR_NODE node)
find_program(GRANULAR_NPM npm)
find_program(GRANULAR_CHROMIUM chromium)
if(NOT GRANULAR_NODE OR NOT GRANULAR_NPM OR NOT GRANULAR_CHROMIUM)
  message(STATUS "tests/browser: node, npm or chromium not found; the browser test is not registered")
  return()
endif()

set(work ${CMAKE_CURRENT_BINARY_DIR})
configure_file(package.json ${work}/package.json COPYONLY)
configure_file(package-lock.json ${work}/package-lock.json COPYONLY)
add_test(NAME browser.npm_ci COMMAND ${GRANULAR_NPM} ci --no-audit --no-fund --loglevel=error
         WORKING_DIRECTORY ${work})
set_tests_properties(browser.npm_ci PROPERTIES FIXTURES_SETUP browser_node_modules
                     LABELS "browser;integration" TIMEOUT 300)
add_test(NAME browser.operator_page COMMAND ${GRANULAR_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/operator_page.test.js
         WORKING_DIRECTORY ${work})
set_tests_properties(browser.operator_page PROPERTIES
  FIXTURES_REQUIRED browser_node_modules
  LABELS "browser;integration"
  TIMEOUT 600
  ENVIRONMENT "GRANULAR=$<TARGET_FILE:granular>;RACK_CELL=${PROJECT_SOURCE_DIR}/host/supervisor/cells/simulated-rack.yaml;CHROMIUM=${GRANULAR_CHROMIUM};NODE_MODULES=${work}/node_modules;OUT_DIR=${work}/out")
