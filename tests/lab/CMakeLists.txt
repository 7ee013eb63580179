# The whole simulated lab: every real process under the supervisor.

# The main job end to end (issue 7): every real process, one subject, Tasks 1-3 free
# then VF, and what its session database must show. 3 to 6 minutes alone on 2 cores.
add_test(NAME sim_lab
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 1500 ENVIRONMENT "AVF_DOMAIN_ID=53")

# The same with DDS Security on (issue 16) runs by hand, not here, until it passes every
# time: `tests/lab/sim_lab_test.sh build . --secure --tasks 3`. Fast DDS 2.9's handshake
# stalls between some pairs of participants (docs/security.md, "Start one after
# another"), and each vfctl command of the run is a new participant.

# Issue 16, part 2: the lab on three hosts (network namespaces joined by a bridge of the
# test's own): a Task 3 trial with the fixture and the clutch across them, with multicast
# and, with multicast off on the bridge, through a discovery server. The secured settings
# (multicast-secure, peers-secure) run by hand for the reason above.
add_test(NAME sim_lab_three_hosts
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          multicast discovery-server)
set_tests_properties(sim_lab_three_hosts PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 900 SKIP_RETURN_CODE 77
  ENVIRONMENT "AVF_DOMAIN_ID=99")

# SIGKILL of experiment-logger in the middle of a trial inside the whole lab (issue 7):
# the supervisor restarts it, the session and trial go on, nothing committed is lost.
add_test(NAME sim_lab_logger_kill
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_logger_kill_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab_logger_kill PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 400
  ENVIRONMENT "AVF_DOMAIN_ID=54")

# Issue 15, item 1: the parameter mistake that drove the robot into FAULT, inside a guided
# trial of the whole lab: refused with reasons, the restore acknowledged, no SAFE or FAULT.
add_test(NAME sim_lab_force_budget
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_force_budget_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab_force_budget PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 400
  ENVIRONMENT "AVF_DOMAIN_ID=68")

# Issue 15, the soak's short form: about 3 minutes of real-time trials (Task 1 free, then
# with the fixture), every process sampled from /proc; asserts 0 lost samples on the
# control and stream topics, no SAFE or FAULT, no restart, RSS growth and fds after the
# first trial, robot-driver's overrun and lateness p99 (bounds: docs/reliability.md, Soak).
# With --fifo: robot-driver and fixture-controller at SCHED_FIFO on their own CPUs, as a
# lab's robot PC runs them (at normal priority a 2-core machine's scheduler alone
# overruns the 1 ms period). RUN_SERIAL: it measures timing.
add_test(NAME sim_lab_soak
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/soak.sh --minutes 2 --tasks 1 --check --fifo --build-dir ${CMAKE_BINARY_DIR})
set_tests_properties(sim_lab_soak PROPERTIES LABELS soak RUN_SERIAL TRUE TIMEOUT 600
  ENVIRONMENT "AVF_DOMAIN_ID=80")

# Issue 15, the fault matrix's short form: in guided Task 1 trials of the whole lab
# (lockstep), SIGKILL of fixture-controller and of experiment-logger, 200 ms of lost
# fixture commands, SIGSTOP of sim-operator; asserts SAFE at missed_ticks_to_safe, zero
# force at release, RUNNING again within 10 s, no FAULT, every loss in a gap row
# (tests/lab/fault_matrix.sh --short --check; docs/reliability.md, "Fault matrix").
add_test(NAME fault_matrix_short
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fault_matrix.sh --short --check --build-dir ${CMAKE_BINARY_DIR})
set_tests_properties(fault_matrix_short PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 900
  ENVIRONMENT "AVF_DOMAIN_ID=70")
