# tests of the datasets module
