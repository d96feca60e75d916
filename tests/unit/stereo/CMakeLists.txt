# Tests of objrec_stereo (issue 4). Real-data tests read ../shared/data and skip with a message where it is absent.
