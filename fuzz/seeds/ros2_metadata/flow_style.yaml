rosbag2_bagfile_information:
  version: 5
  storage_identifier: mcap
  relative_file_paths: [bag_0.mcap]
  duration: {nanoseconds: 990000000}
  message_count: 65
