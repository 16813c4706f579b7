rosbag2_bagfile_information:
  storage_identifier: sqlite3
  relative_file_paths:
  - bag_0.db3
