from plancc.cli.main import main

raise SystemExit(main())
