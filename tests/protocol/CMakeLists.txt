granular_add_gtest(test_protocol_codec
  SOURCES test_codec.cpp test_messages.cpp test_generated_files.cpp
  LIBS granular::protocol granular::protocol_docs
  LABELS unit)
