# CTest label `browser`: report.html and the batch's index.html in headless Chromium (Debian's chromium
# and chromium-driver, scripts/install-deps.sh), driven over WebDriver by report_page_test.py (standard
# library only). Without Chromium a test says so in one line and fails, unless GRASPSIM_SKIP_BROWSER=1
# (then CTest reports it skipped); with CI set it fails regardless. docs/report.md.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(artifacts ${PROJECT_BINARY_DIR}/test-artifacts)
foreach(case default none_held batch hostile)
  add_test(NAME browser_report_${case}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/report_page_test.py ${case}
                   --graspsim $<TARGET_FILE:graspsim> --source ${PROJECT_SOURCE_DIR}
                   --work ${artifacts}/browser --artifacts ${artifacts})
  set_tests_properties(browser_report_${case} PROPERTIES LABELS browser TIMEOUT 900 SKIP_RETURN_CODE 77
                       ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endforeach()
