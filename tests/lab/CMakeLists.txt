# The whole simulated lab: every real process under the supervisor.

# The main job end to end (issue 7): every real process, one subject, Tasks 1-3 free
# then VF, and what its session database must show. 3 to 6 minutes alone on 2 cores.
add_test(NAME sim_lab
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 1500 ENVIRONMENT "AVF_DOMAIN_ID=153")

# SIGKILL of experiment-logger in the middle of a trial inside the whole lab (issue 7):
# the supervisor restarts it, the session and trial go on, nothing committed is lost.
add_test(NAME sim_lab_logger_kill
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_logger_kill_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab_logger_kill PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 400
  ENVIRONMENT "AVF_DOMAIN_ID=154")

# Issue 15, item 1: the parameter mistake that drove the robot into FAULT, inside a guided
# trial of the whole lab: refused with reasons, the restore acknowledged, no SAFE or FAULT.
add_test(NAME sim_lab_force_budget
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_force_budget_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab_force_budget PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 400
  ENVIRONMENT "AVF_DOMAIN_ID=168")
