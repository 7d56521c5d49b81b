lasercam_add_gtest(test_registration SOURCES test_registration.cpp
                   LIBS lasercam::ws_registration LABELS registration)
