punctual_add_test(punctual_core_tests
  SOURCES
    AuxiliaryTest.cpp
    EvaluationTest.cpp
    FormulaTest.cpp
    MatchingTest.cpp
    OutcomeTest.cpp
    PlausibilityTest.cpp
    PredictorsTest.cpp
    PrintableTest.cpp
    RateLimitTest.cpp
    StatisticsTest.cpp
  LIBS punctual::core
)
