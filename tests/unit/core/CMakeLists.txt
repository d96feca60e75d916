# (tests of this component are added here)
