"""What every layer of sim/ shares; it imports nothing of sim/ but itself."""
