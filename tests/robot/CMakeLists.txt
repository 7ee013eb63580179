# tests of avf_robot (issue 4, in progress)
