punctual_add_test(punctual_core_tests
  SOURCES
    AuxiliaryTest.cpp
    FormulaTest.cpp
    MatchingTest.cpp
    OutcomeTest.cpp
    StatisticsTest.cpp
  LIBS punctual::core
)
