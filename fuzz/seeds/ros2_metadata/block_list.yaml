rosbag2_bagfile_information:
  version: 8
  storage_identifier: "mcap"
  relative_file_paths:
    - bag_0.mcap
  files:
    - path: bag_0.mcap
      message_count: 65
