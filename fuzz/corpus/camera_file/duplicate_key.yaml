fx: 300
fx: 200
